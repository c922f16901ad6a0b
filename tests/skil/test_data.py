import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from skil.data import DataFormatError, format_examples, read_examples, read_problem, write_examples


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


@pytest.mark.parametrize("label", ["12", "", "two words", "-3.5"])
def test_label_that_cannot_be_written(label):
    with pytest.raises(ValueError):
        format_examples(np.zeros((1, 15, 6)), [label])


def test_labels_without_blank_lines_and_inferred_sample_count(tmp_path):
    path = tmp_path / "short.data"
    path.write_text("a\n" + "1 2 3 4 5 6\n" * 4 + "b\n" + "6 5 4 3 2 1\n" * 4)
    traces, labels = read_examples(path, samples=None)
    assert traces.shape == (2, 4, 6) and labels == ["a", "b"]


labels = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(
    hnp.arrays(np.int64, (n, 15, 6), elements=st.integers(-5000, 5000)),
    st.lists(labels, min_size=n, max_size=n))))
def test_round_trip(tmp_path_factory, case):
    traces, names = case
    path = tmp_path_factory.mktemp("rt") / "x.data"
    write_examples(path, traces, names)
    read, read_labels = read_examples(path)
    assert np.array_equal(read, traces) and read_labels == names


@settings(max_examples=20, deadline=None)
@given(hnp.arrays(np.float64, (2, 15, 6), elements=st.floats(-1e6, 1e6, allow_nan=False)))
def test_round_trip_floats(tmp_path_factory, traces):
    path = tmp_path_factory.mktemp("rtf") / "x.data"
    write_examples(path, traces, ["a", "b"])
    assert np.array_equal(read_examples(path)[0], traces)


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
