"""The episode store: indexed retrieval, utility accounts, forgetting, bad files, and durability
under SIGKILL."""
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from golog.reader import read_term
from recovery_ebl.ebl import Schema
from recovery_ebl.store import EpisodeStore, StoreError


def schema(operator="pick_part_from_pallet", failure="collision", steps=()):
    head = read_term(f"{operator}(R, T, Obj, Part, Pal, Sys)")
    return Schema(head, failure, [], [], [read_term(s) for s in steps])


def test_retrieval_by_failed_operator_and_failure_and_the_utility_account(tmp_path):
    store = EpisodeStore(tmp_path / "episodes.sqlite")
    a = store.add(schema(), [], planning_seconds=0.8)
    b = store.add(schema("assemble_component", "mating_failure", ["discard_object(R, T, Obj)"]), ["discard_object"], 0.9)
    assert store.add(schema(), []) == a                      # the same schema is stored once
    assert [e.id for e in store.candidates("pick_part_from_pallet", "collision")] == [a]
    assert store.candidates("pick_part_from_pallet", "mating_failure") == []
    store.record_use(b, True, 0.05)
    store.record_use(b, False, 0.05)
    episode = store.get(b)
    assert (episode.uses, episode.successes) == (2, 1)
    assert episode.payoff == pytest.approx(0.9 - 0.1)
    assert episode.as_dict()["failed_operator"] == "assemble_component"
    # the index is used: the query plan searches by_failure rather than scanning the table
    plan = store.db.execute("EXPLAIN QUERY PLAN SELECT * FROM episodes WHERE failed_operator=? AND failure=?",
                            ("a", "b")).fetchall()
    assert any("by_failure" in str(row) for row in plan)
    store.close()


def test_schemas_that_do_not_pay_are_forgotten(tmp_path):
    store = EpisodeStore(tmp_path / "episodes.sqlite")
    useless = store.add(schema(), [], 0.5)
    useful = store.add(schema(failure="obstruction"), [], 0.5)
    for _ in range(3):
        store.record_use(useless, False, 0.01)
        store.record_use(useful, True, 0.01)
    assert store.forget_unprofitable(min_uses=3) == [useless]
    assert [e.id for e in store.all()] == [useful]
    assert store.forget(useful) and not store.forget(useful)


def test_a_corrupt_or_foreign_file_is_refused_and_left_as_it_was(tmp_path):
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database" * 100)
    with pytest.raises(StoreError, match="not an episode store"):
        EpisodeStore(junk)
    assert junk.read_bytes() == b"this is not a database" * 100
    foreign = tmp_path / "foreign.sqlite"
    db = sqlite3.connect(foreign)
    db.execute("CREATE TABLE users (name TEXT)")
    db.commit()
    db.close()
    with pytest.raises(StoreError, match="holds the tables users"):
        EpisodeStore(foreign)
    store = EpisodeStore(tmp_path / "episodes.sqlite")
    store.db.execute("INSERT INTO episodes (failed_operator, failure, schema, skeleton) VALUES ('x', 'y', 'episode(', '')")
    with pytest.raises(StoreError, match="episode 1 does not read as a schema"):
        store.all()


WRITER = """
import sys, time
sys.path.insert(0, {root!r})
from golog.reader import read_term
from recovery_ebl.ebl import Schema
from recovery_ebl.store import EpisodeStore
store = EpisodeStore({path!r})
i = 0
while True:
    i += 1
    head = read_term("pick_part_from_pallet(R, T, Obj, Part, Pal, Sys)")
    episode = store.add(Schema(head, "collision", [], [], [read_term(f"feed_part(F, O, P{{i}})")]), [], 0.1)
    print(episode, flush=True)
"""


def test_a_campaign_killed_mid_write_loses_no_committed_episode(tmp_path):
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    path = tmp_path / "episodes.sqlite"
    writer = subprocess.Popen([sys.executable, "-c", WRITER.format(root=root, path=str(path))], stdout=subprocess.PIPE,
                              text=True)
    committed = []
    deadline = time.time() + 60
    while len(committed) < 40 and time.time() < deadline:
        line = writer.stdout.readline()
        if line:
            committed.append(int(line))
    os.kill(writer.pid, signal.SIGKILL)
    writer.wait()
    assert len(committed) >= 40
    store = EpisodeStore(path)
    ids = {e.id for e in store.all()}
    assert set(committed) <= ids                  # every episode reported as stored is there
    assert all(e.schema.operator == "pick_part_from_pallet" for e in store.all())


def test_a_soak_keeps_the_store_an_assembly_that_missed_a_target_started_from(tmp_path, monkeypatch):
    from benchmarks import soak

    def assembly(seed, faults, store):          # each learns an episode; the second loses a part
        store.add(schema(steps=[f"feed_part(F, O, P{seed})"]), [], 0.1)
        return {"seed": seed, "end": "safe_stop", "faults": 1, "seconds": 0.0,
                "parts_unaccounted": ["p_o1: gone"] if seed == 2 else []}

    monkeypatch.setattr(soak, "soak_one", assembly)
    log = tmp_path / "soak.jsonl"
    assert soak.main(["--assemblies", "3", "--seed", "1", "--log", str(log)]) == 1     # a target missed
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert [r["episodes_before"] for r in records] == [0, 1, 2]
    assert "store_before" not in records[0] and "store_before" not in records[2]
    kept = EpisodeStore(records[1]["store_before"])
    assert records[1]["store_before"] == str(tmp_path / "soak.seed2.sqlite") and len(kept) == 1
