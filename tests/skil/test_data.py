import re
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from skil import data
from skil.data import MAX_ABS_VALUE, DataFormatError, format_examples, read_examples, read_problem, write_examples


def test_real_files_read_completely(lp1, lp4):
    assert lp1.traces.shape == (88, 15, 6)
    assert lp4.traces.shape == (117, 15, 6)
    counts = dict(zip(*np.unique(lp1.single_labels().astype(str), return_counts=True)))
    assert counts == {"normal": 21, "collision": 17, "fr_collision": 16, "obstruction": 34}
    counts = dict(zip(*np.unique(lp4.single_labels().astype(str), return_counts=True)))
    assert counts == {"normal": 24, "collision": 72, "obstruction": 21}
    # the data README: examples 24 and 44 of LP4 are identical collisions
    assert np.array_equal(lp4.traces[24], lp4.traces[44])
    assert lp4.single_labels()[24] == lp4.single_labels()[44] == "collision"
    # first sample of the first example of lp1
    assert lp1.traces[0, 0].tolist() == [-1, -1, 63, -3, -1, 0]


def _example(label="normal", rows=15, value="1"):
    return label + "\n" + "".join("\t" + "\t".join([value] * 6) + "\n" for _ in range(rows)) + "\n\n"


def _error(tmp_path, text):
    path = tmp_path / "bad.data"
    path.write_text(text)
    with pytest.raises(DataFormatError) as caught:
        read_examples(path)
    return caught.value, path


def test_wrong_row_count_names_file_and_line(tmp_path):
    error, path = _error(tmp_path, _example() + _example("collision", rows=14))
    assert error.path == str(path) and error.line == 19
    assert "14 samples" in str(error) and str(path) in str(error)


def test_non_number_names_line_and_column(tmp_path):
    text = _example() + "collision\n\t1\t2\tx3\t4\t5\t6\n" + "\t1\t1\t1\t1\t1\t1\n" * 14
    error, _ = _error(tmp_path, text)
    assert (error.line, error.column) == (20, 6)
    assert "'x3'" in str(error)


def test_missing_label_is_an_error(tmp_path):
    text = _example() + "\t1\t1\t1\t1\t1\t1\n" * 15
    error, _ = _error(tmp_path, text)
    assert error.line == 19 and "label" in str(error)


def test_not_a_data_file(tmp_path):
    error, _ = _error(tmp_path, "# Robot Execution Failures\n\nSome text.\n")
    assert error.line == 1 and "class label (one word)" in str(error)


def test_wrong_field_count(tmp_path):
    text = _example() + "collision\n\t1\t2\t3\t4\t5\n" + "\t1\t1\t1\t1\t1\t1\n" * 14
    error, _ = _error(tmp_path, text)
    assert error.line == 20 and "found 5" in str(error)


def test_empty_file(tmp_path):
    error, _ = _error(tmp_path, "\n\n")
    assert "no examples" in str(error)


def test_several_files_become_attributes(tmp_path):
    traces = np.arange(2 * 15 * 6).reshape(2, 15, 6)
    write_examples(tmp_path / "lp2.data.txt", traces, ["normal", "collision"])
    write_examples(tmp_path / "lp3.data.txt", traces, ["ok", "moved"])
    problem = read_problem([tmp_path / "lp2.data.txt", tmp_path / "lp3.data.txt"])
    assert problem.attributes == ("lp2", "lp3")
    assert problem.labels["lp3"].tolist() == ["ok", "moved"]
    other = traces.copy()
    other[1, 3, 2] += 1
    write_examples(tmp_path / "other.data.txt", other, ["ok", "moved"])
    with pytest.raises(DataFormatError) as caught:
        read_problem([tmp_path / "lp2.data.txt", tmp_path / "other.data.txt"])
    assert "example 1" in str(caught.value) and caught.value.line == 19


@pytest.mark.parametrize("label", ["12", "", "two words", "-3.5", "_", "caf\u00e9", "a\x07", "a.b"])
def test_label_that_cannot_be_written(label):
    with pytest.raises(ValueError):
        format_examples(np.zeros((1, 15, 6)), [label])


def test_labels_without_blank_lines_and_inferred_sample_count(tmp_path):
    path = tmp_path / "short.data"
    path.write_text("a\n" + "1 2 3 4 5 6\n" * 4 + "b\n" + "6 5 4 3 2 1\n" * 4)
    traces, labels = read_examples(path, samples=None)
    assert traces.shape == (2, 4, 6) and labels == ["a", "b"]


LABEL = r"[A-Za-z0-9_-]*[A-Za-z][A-Za-z0-9_-]*"
labels = st.from_regex(LABEL, fullmatch=True).filter(lambda label: len(label) <= 20)
values = st.one_of(st.integers(-MAX_ABS_VALUE, MAX_ABS_VALUE).map(float),
                   st.floats(-MAX_ABS_VALUE, MAX_ABS_VALUE, allow_nan=False, allow_subnormal=True))
traces_and_labels = st.tuples(st.integers(1, 5), st.integers(1, 16)).flatmap(lambda shape: st.tuples(
    hnp.arrays(np.float64, (shape[0], shape[1], 6), elements=values),
    st.lists(labels, min_size=shape[0], max_size=shape[0])))


@settings(max_examples=60, deadline=None)
@given(traces_and_labels)
def test_write_then_read_is_the_identity(tmp_path_factory, case):
    traces, names = case
    path = tmp_path_factory.mktemp("rt") / "x.data"
    write_examples(path, traces, names)
    read, read_labels = read_examples(path, samples=None)
    assert read.shape == traces.shape and read_labels == names
    assert np.array_equal(read, traces)  # every bit: the writer's decimals read back to the same doubles


def _reference_read(text: str):
    """The format as the module docstring states it, read line by line: (traces, labels), or None
    where the file breaks a rule."""
    if re.search(r"[^\t\n\r\x20-\x7e]|\r(?!\n)", text):
        return None
    examples, names, current = [], [], None
    for line in text.split("\n"):
        words = line.split()
        if not words:
            current = None
        elif len(words) == 1 and re.fullmatch(LABEL, words[0]):
            current = []
            examples.append(current)
            names.append(words[0])
        elif (current is not None and len(words) == 6
              and all(re.fullmatch(r"-?[0-9]+(\.[0-9]+)?", w) and abs(float(w)) <= MAX_ABS_VALUE for w in words)):
            current.append([float(w) for w in words])
        else:
            return None
    if not examples or any(len(e) != 15 for e in examples):
        return None
    return np.array(examples), names


# what fuzzing found the old reader to accept, and characters near the rules' edges
noise = st.sampled_from(["0", "7", "-", ".", "_", "e", "E", "+", " ", "\t", "\r", "\n", "\x0c", "\x0b", "\x00", "\x07",
                         "x", "1_000", "1e300", "nan", "inf", ".5", "1.2.3", "--1", "3-", "\u0661", "\uff11", "\u00e9",
                         "\u2028", "\x85", "0.5", "12345678"])
mutations = st.lists(st.tuples(st.integers(0, 10 ** 6), st.integers(0, 3), noise), min_size=1, max_size=4)


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 3), mutations)
def test_a_mutated_file_reads_as_the_rules_say_or_raises_the_package_error(tmp_path_factory, n, edits):
    text = format_examples(np.arange(n * 90).reshape(n, 15, 6) - 40, ["normal", "fr_collision", "x-2"][:n])
    for position, removed, inserted in edits:
        position %= len(text) + 1
        text = text[:position] + inserted + text[position + removed:]
    path = tmp_path_factory.mktemp("fuzz") / "x.data"
    path.write_bytes(text.encode("utf-8"))
    expected = _reference_read(text)
    try:
        traces, names = read_examples(path)
    except DataFormatError as error:
        assert expected is None, str(error)
        assert error.line is not None and 1 <= error.line <= text.count("\n") + 1
        assert error.column is None or error.column >= 1
        return
    assert expected is not None
    assert np.array_equal(traces, expected[0]) and names == expected[1]
    assert np.all(np.abs(traces) <= MAX_ABS_VALUE)


def _lines(label, row, rows=15):
    return f"{label}\n" + f"{row}\n" * rows


@pytest.mark.parametrize("text, line, column, message", [
    # found by fuzzing: each was read as data before
    (_lines("normal", "\t1_000\t1\t1\t1\t1\t1"), 2, 2, "not a number: '1_000'"),
    (_lines("normal", "\t1\t\u0661\u0662\t1\t1\t1\t1"), 2, 4, "non-ASCII character '\u0661' (U+0661)"),
    (_lines("normal", "\t1\t1\t\uff11\t1\t1\t1"), 2, 6, "non-ASCII character '\uff11' (U+FF11)"),
    (_lines("nor\x07mal", "\t1\t1\t1\t1\t1\t1"), 1, 4, r"control character '\x07'"),
    (_lines("normal", "\t1\t1\t1e300\t1\t1\t1"), 2, 6, "not a number: '1e300'"),
    (_lines("normal", "\t1\t1\t1" + "0" * 400 + "\t1\t1\t1"), 2, 6, "out of range (at most 1000000"),
    (_lines("normal", "\t1\t1\t1\t1\t1\t1", 3) + "\t1\t1\x0c\t1\t1\t1\t1\n" + "\t1\t1\t1\t1\t1\t1\n" * 11, 5, 5,
     r"control character '\x0c'"),
    (_lines("normal", "\tnan\t1\t1\t1\t1\t1"), 2, 2, "not a number: 'nan'"),
    (_lines("normal", "\t1\t1\t1\t1\t1\t-inf"), 2, 12, "not a number: '-inf'"),
    (_lines("normal", "\t1\t+1\t1\t1\t1\t1"), 2, 4, "not a number: '+1'"),
    (_lines("normal", "\t1.\t1\t1\t1\t1\t1"), 2, 2, "not a number: '1.'"),
    (_lines("normal", "\t1\t1\t1\r\t1\t1\t1"), 2, 7, "carriage return not followed by a line feed"),
    (_lines("a/b", "\t1\t1\t1\t1\t1\t1"), 1, 1, "not a class label: 'a/b'"),
    (_lines("12", "\t1\t1\t1\t1\t1\t1"), 1, 1, "sample line without a class label"),
    (_lines("normal", "\t1\t1\t1\t1\t1\t1") + "\xff", 17, 1, "byte 0xff, not text"),
])
def test_what_the_reader_refuses_is_named_at_its_line_and_column(tmp_path, text, line, column, message):
    path = tmp_path / "bad.data"
    path.write_bytes(text.encode("utf-8") if "\xff" not in text else text.encode("latin-1"))
    with pytest.raises(DataFormatError) as caught:
        read_examples(path)
    assert (caught.value.line, caught.value.column) == (line, column), str(caught.value)
    assert message in str(caught.value) and str(caught.value).startswith(f"{path}:{line}:{column}: ")


def test_decimals_and_crlf_line_ends_are_read(tmp_path):
    path = tmp_path / "ok.data"
    path.write_bytes(_lines("normal", "  -3.25 0.1 0 -0 007 1000000").replace("\n", "\r\n").encode())
    traces, names = read_examples(path)
    assert names == ["normal"] and traces[0, 0].tolist() == [-3.25, 0.1, 0.0, 0.0, 7.0, 1e6]


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, 1e6 + 1, -2e9])
def test_the_writer_refuses_what_the_reader_would(value):
    traces = np.zeros((2, 15, 6))
    traces[1, 3, 4] = value
    with pytest.raises(ValueError, match="example 1, sample 3: Ty"):
        format_examples(traces, ["a", "b"])


def test_blocks_of_lines_read_as_one(data_dir, monkeypatch, tmp_path):
    whole = read_examples(data_dir / "lp4.data.txt")
    monkeypatch.setattr(data, "_BLOCK_BYTES", 1000)  # lp4 is 60 kB: many blocks, cut inside examples
    traces, names = read_examples(data_dir / "lp4.data.txt")
    assert np.array_equal(traces, whole[0]) and names == whole[1]
    lines = (data_dir / "lp4.data.txt").read_text().split("\n")
    lines[1500] = lines[1500].replace("\t", "\tx", 1)
    (tmp_path / "bad.data").write_text("\n".join(lines))
    with pytest.raises(DataFormatError) as caught:
        read_examples(tmp_path / "bad.data")
    assert (caught.value.line, caught.value.column) == (1501, 2)


def test_reading_takes_memory_proportional_to_the_file(data_dir, tmp_path):
    text = (data_dir / "lp4.data.txt").read_text()
    path = tmp_path / "big.data"
    path.write_text("\n\n\n".join([text] * 100))  # 3.4 MB, 11 700 examples
    tracemalloc.start()
    traces, _ = read_examples(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert traces.shape == (11700, 15, 6)
    # the bytes, the traces (twice, while joined) and one block's temporaries; the old reader took 25 times the file
    assert peak < 2 * path.stat().st_size + 2 * traces.nbytes + 64 * 2 ** 20


def test_writer_reproduces_the_real_uci_files_byte_for_byte(data_dir):
    for name in ("lp1.data.txt", "lp4.data.txt"):
        text = (data_dir / name).read_text()
        traces, labels = read_examples(data_dir / name)
        assert format_examples(traces, labels) == text, name


def test_the_reader_agrees_with_an_independent_parser(data_dir):
    text = (data_dir / "lp1.data.txt").read_text()
    traces, labels = read_examples(data_dir / "lp1.data.txt")
    blocks = [b.split("\n") for b in text.split("\n\n\n")]
    assert labels == [b[0] for b in blocks]
    other = [[[int(v) for v in row.split("\t")[1:]] for row in b[1:16]] for b in blocks]
    assert np.array_equal(traces, np.array(other))
