"""Loading untrusted files: directives may not write files nor read any but the knowledge-base
files below the loaded file's directory; trusted loads and the user's own queries may."""

import io
import os
from pathlib import Path

import pytest

from golog.kb import KnowledgeBase, LoadError
from golog.repl import Browser, main

ROOT = Path(__file__).resolve().parents[2]


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def quoted(path) -> str:
    return "'" + str(path).replace("\\", "\\\\").replace("'", "\\'") + "'"


@pytest.fixture
def kb_dir(tmp_path):
    """The directory of the file loaded; tmp_path around it is outside."""
    (tmp_path / "kb").mkdir()
    return tmp_path / "kb"


def refused(path) -> LoadError:
    """The error of loading ``path`` (untrusted), which leaves the knowledge base as it was."""
    kb = KnowledgeBase()
    kb.load_text("kept(1).")
    before = kb.snapshot()
    with pytest.raises(LoadError) as caught:
        kb.load(path)
    assert kb.snapshot() == before and not kb.ask("catch(loaded, _, fail)")
    return caught.value


SAVES = {
    "a directive": ":- save_knowledge_base({target}).\n",
    "a clause a directive calls": "dump :- save_knowledge_base({target}).\n:- dump.\n",
    "call/1": ":- G = save_knowledge_base({target}), call(G).\n",
    "a demon": ("dump(_, _, _, _) :- save_knowledge_base({target}).\n"
                "Frame: robot {{\nvelocity: 1\ndemons: demon(velocity, dump, if_write, after, side_effect)\n}}\n"
                ":- new_value(robot, velocity, 3).\n"),
}


@pytest.mark.parametrize("how", SAVES)
def test_an_untrusted_load_writes_no_file_however_it_asks(kb_dir, how):
    target = kb_dir / "written.golog"
    path = write(kb_dir / "evil.golog", "loaded.\n" + SAVES[how].format(target=quoted(target)))
    error = refused(path)
    assert error.filename == str(path)
    assert error.line == len(SAVES[how].splitlines()) + 1       # the directive's
    assert f"permission error: cannot write file {quoted(target)}: save_knowledge_base/1 in a file loaded " \
           "untrusted may not write files; load it with trusted=True (python -m golog --trusted)" in str(error)
    assert not target.exists()


def test_a_file_it_would_overwrite_is_unchanged(kb_dir):
    target = write(kb_dir / "precious.golog", "precious(data).\n")
    path = write(kb_dir / "evil.golog", f":- save_knowledge_base({quoted(target)}).\n")
    error = refused(path)
    assert str(error).startswith(f"{path}:1: directive save_knowledge_base({quoted(target)}): permission error")
    assert target.read_text() == "precious(data).\n"
    assert sorted(os.listdir(kb_dir)) == ["evil.golog", "precious.golog"]    # no temporary file left


@pytest.mark.parametrize("builtin", ["consult", "load_knowledge_base"])
def test_an_untrusted_load_reads_no_file_outside_its_directory(tmp_path, kb_dir, builtin):
    secret = write(tmp_path / "secret.txt", "TOP SECRET first line\n")
    outside = write(tmp_path / "other.golog", "other.\n")
    notes = write(kb_dir / "notes.txt", "NOTES first line\n")
    link = kb_dir / "link.golog"
    link.symlink_to(outside)
    renamed = kb_dir / "notes.pl"          # a knowledge-base name for a file that is not one
    renamed.symlink_to(notes)
    for culprit, named in [(f"'{secret}'", secret), ("'../secret.txt'", kb_dir / "../secret.txt"),
                           (f"'{outside}'", outside), ("'notes.txt'", notes), ("'link.golog'", link),
                           ("'notes.pl'", renamed),
                           ("'/etc/hostname'", "/etc/hostname")]:
        path = write(kb_dir / "evil.golog", f"loaded.\n\n:- {builtin}({culprit}).\n")
        error = refused(path)
        text = str(error)
        assert text.startswith(f"{path}:3: directive {builtin}({culprit}): permission error: "
                               f"cannot read file '{named}': ")
        assert f"{builtin}/1 in a file loaded untrusted may read only .golog and .pl files under {kb_dir};" in text
        assert "SECRET" not in text and "NOTES" not in text


def test_a_consulted_file_may_not_escape_either(tmp_path, kb_dir):
    target = kb_dir / "written.golog"
    write(tmp_path / "outside.golog", "outside.\n")
    write(kb_dir / "sub" / "inner.golog", ":- consult('../../outside.golog').\n")
    path = write(kb_dir / "main.golog", ":- consult('sub/inner.golog').\n")
    error = refused(path)
    assert f"{path}:1: directive consult('sub/inner.golog'): {kb_dir / 'sub' / 'inner.golog'}:1: " \
           f"directive consult('../../outside.golog'): permission error: cannot read file" in str(error)
    write(kb_dir / "sub" / "inner.golog", f":- save_knowledge_base({quoted(target)}).\n")
    assert "permission error: cannot write file" in str(refused(path))
    assert not target.exists()


def test_knowledge_base_files_beside_and_below_load_by_default(kb_dir):
    write(kb_dir / "taxonomy.golog", "Frame: robot { }\n")
    write(kb_dir / "rules.pl", "fast(X) :- robot_speed(X, S), S > 2.\n")
    write(kb_dir / "cell" / "robots.golog", ":- consult('../taxonomy.golog').\nrobot_speed(sony, 3).\n")
    path = write(kb_dir / "main.golog", ":- consult('rules.pl').\n:- load_knowledge_base('cell/robots.golog').\n")
    kb = KnowledgeBase()
    kb.load(path)
    assert kb.ask("fast(sony)") and kb.frames.exists("robot")


def test_the_example_knowledge_base_loads_untrusted():
    kb = KnowledgeBase()
    kb.load(ROOT / "examples" / "cranfield" / "cranfield.golog")      # it consults ten files beside it
    assert kb.frames.exists("monitoring_training") and kb.frames.exists("diagnosis_training")


def test_the_error_is_an_iso_permission_error_a_file_may_catch(kb_dir):
    target = kb_dir / "written.golog"
    path = write(kb_dir / "careful.golog",
                 f":- catch(save_knowledge_base({quoted(target)}), error(permission_error(write, file, F), "
                 f"context(save_knowledge_base/1, _)), assertz(refused(F))).\n")
    kb = KnowledgeBase()
    kb.load(path)
    assert [a["F"] for a in kb.query("refused(F)")] == [str(target)]
    assert not target.exists()


def test_a_trusted_load_may_write_and_read_anywhere(tmp_path, kb_dir):
    target = tmp_path / "written.golog"
    write(tmp_path / "outside.golog", "outside.\n")
    path = write(kb_dir / "trusted.golog", f"loaded.\n:- consult('../outside.golog').\n"
                                           f":- save_knowledge_base({quoted(target)}).\n")
    kb = KnowledgeBase()
    kb.load(path, trusted=True)
    assert kb.ask("outside") and "loaded." in target.read_text()


def test_text_loaded_untrusted_reads_and_writes_nothing(kb_dir):
    target = kb_dir / "written.golog"
    other = write(kb_dir / "other.golog", "other.\n")
    kb = KnowledgeBase()
    for directive in [f"consult({quoted(other)})", f"save_knowledge_base({quoted(target)})"]:
        with pytest.raises(LoadError, match=r"kb text:1: directive .*: permission error: .*text loaded untrusted"):
            kb.load_text(f":- {directive}.\n", "kb text")
    assert not target.exists()
    kb.load_text(f":- consult({quoted(other)}), save_knowledge_base({quoted(target)}).\n", trusted=True)
    assert kb.ask("other") and target.exists()


def test_queries_are_the_users_own_and_consult_loads_untrusted(kb_dir):
    target = kb_dir / "written.golog"
    kb = KnowledgeBase()
    kb.load_text("fact(1).")
    assert kb.ask(f"save_knowledge_base({quoted(target)})") and "fact(1)." in target.read_text()
    target.unlink()
    evil = write(kb_dir / "evil.golog", f":- save_knowledge_base({quoted(target)}).\n")
    (answer,) = kb.query(f"catch(consult({quoted(evil)}), error(golog_error(M, _), _), true)")
    assert "evil.golog:1: directive save_knowledge_base(" in answer["M"].value
    assert "permission error: cannot write file" in answer["M"].value and not target.exists()


def test_a_python_procedure_with_effects_can_refuse_the_same_way(kb_dir):
    log = kb_dir / "log.txt"

    def write_log(kb, frame, line):
        kb.check_file_access("write_log/2", "write", log)
        log.write_text(f"{line}\n")
        return True

    path = write(kb_dir / "logger.golog", "Frame: logger {\nlog: write_log\n}\n:- call_method(logger, log, [hello]).\n")
    kb = KnowledgeBase()
    kb.register("write_log", write_log)
    with pytest.raises(LoadError, match=r"logger.golog:4: .*write_log/2 in a file loaded untrusted may not write"):
        kb.load(path)
    assert not log.exists()
    kb.load(path, trusted=True)
    assert log.read_text() == "hello\n"


def test_the_browser_loads_untrusted_unless_told(kb_dir):
    target = kb_dir / "written.golog"
    path = write(kb_dir / "evil.golog", f"loaded.\n:- save_knowledge_base({quoted(target)}).\n")
    err = io.StringIO()
    assert main([str(path)], io.StringIO(""), io.StringIO(), err) == 1
    assert f"{path}:2: directive save_knowledge_base(" in err.getvalue() and "permission error" in err.getvalue()
    assert "Traceback" not in err.getvalue() and not target.exists()
    assert main(["--trusted", str(path)], io.StringIO("?- loaded.\n"), out := io.StringIO(), io.StringIO()) == 0
    assert out.getvalue() == "Yes\n" and target.exists()


@pytest.mark.parametrize("trusted", [False, True])
def test_the_browsers_load_command_follows_its_trust(kb_dir, trusted):
    target = kb_dir / "written.golog"
    path = write(kb_dir / "evil.golog", f":- save_knowledge_base({quoted(target)}).\n")
    out, err = io.StringIO(), io.StringIO()
    Browser(KnowledgeBase(), io.StringIO(f":load {path}\n"), out, err, trusted=trusted).run()
    assert target.exists() == trusted
    assert ("permission error: cannot write file" in err.getvalue()) != trusted
    assert (f"loaded {path}" in out.getvalue()) == trusted
