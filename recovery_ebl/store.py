"""The episode store: generalised recovery episodes in SQLite (a file next to the knowledge base,
WAL journal, one transaction per change), indexed by failed operator and failure class so that
retrieval reads only the schemas of the failed operator.

Each schema keeps its utility account (the utility problem, original-system.md): how often it was
tried and succeeded, the planning time it saved (what replanning took when it was learned, against
what matching it costs), so that schemas that do not pay can be forgotten.
"""
from __future__ import annotations

import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, Literal

from .ebl import Schema
from .errors import SupervisorError

FORMAT = "recovery_ebl episodes 1"


class StoreError(SupervisorError):
    """The store file cannot be used (corrupt, foreign, a schema that does not read)."""


@dataclass
class Episode:
    id: int
    schema: Schema
    failure: str
    skeleton: str
    uses: int
    successes: int
    saved_seconds: float          # planning time saved, summed over successful uses
    match_seconds: float          # time spent matching it, summed over all uses
    created: float

    @property
    def operator(self) -> str:
        return self.schema.operator

    @property
    def payoff(self) -> float:
        """Seconds it has saved, net of what matching it cost."""
        return self.saved_seconds - self.match_seconds

    @property
    def frame(self) -> str:
        return f"episode_{self.id}"

    def frame_text(self) -> str:
        """The episode as a recovery_episode frame (golog text, as show_frame prints it)."""
        return (f"Frame: {self.frame} {{\nisa: recovery_episode\nfailed_operator: {self.operator}\n"
                f"failure: {self.failure}\nepisode_schema: {self.schema.text()}\n"
                f"skeleton: [{', '.join(self.skeleton.split())}]\nuses: {self.uses}\nsuccesses: {self.successes}\n"
                f"savings: {round(self.payoff, 4)}\n}}\n")

    def as_dict(self) -> dict[str, object]:
        return {"id": self.id, "failed_operator": self.operator, "failure": self.failure,
                "skeleton": self.skeleton, "uses": self.uses, "successes": self.successes,
                "savings": round(self.payoff, 4), "schema": self.schema.text()}


class EpisodeStore:
    """Episodes in an SQLite file (`":memory:"` for none)."""

    def __init__(self, path: str | Path = ":memory:") -> None:
        self.path = str(path)
        try:
            self.db = sqlite3.connect(self.path, timeout=10.0, isolation_level=None)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            tables = {r[0] for r in self.db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
            if not tables:
                with self._transaction():
                    self.db.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)")
                    self.db.execute("INSERT INTO meta VALUES ('format', ?)", (FORMAT,))
                    self.db.execute("""CREATE TABLE episodes (id INTEGER PRIMARY KEY, failed_operator TEXT NOT NULL,
                        failure TEXT NOT NULL, schema TEXT NOT NULL, skeleton TEXT NOT NULL, uses INTEGER DEFAULT 0,
                        successes INTEGER DEFAULT 0, saved REAL DEFAULT 0, match REAL DEFAULT 0, created REAL)""")
                    self.db.execute("CREATE INDEX by_failure ON episodes (failed_operator, failure)")
            else:
                found = self.db.execute("SELECT value FROM meta WHERE key='format'").fetchone() \
                    if "meta" in tables else None
                if found is None or found[0] != FORMAT:
                    raise StoreError(f"{self.path}: not an episode store (it holds the tables "
                                     f"{', '.join(sorted(tables))})")
        except sqlite3.DatabaseError as error:
            raise StoreError(f"{self.path}: not an episode store ({error})") from None
        self._schemas: dict[tuple[int, str], Schema] = {}     # read once: parsing costs more than the query

    def _transaction(self) -> _Transaction:
        return _Transaction(self.db)

    def close(self) -> None:
        self.db.close()

    # ------------------------------------------------------------ changes
    def add(self, schema: Schema, skeleton: list[str], planning_seconds: float = 0.0) -> int:
        """Store a schema (the same schema again only adds nothing); its id."""
        text = schema.text()
        with self._transaction():
            row = self.db.execute("SELECT id FROM episodes WHERE failed_operator=? AND schema=?",
                                  (schema.operator, text)).fetchone()
            if row:
                return row[0]
            cursor = self.db.execute("INSERT INTO episodes (failed_operator, failure, schema, skeleton, saved, created) "
                                     "VALUES (?, ?, ?, ?, 0, ?)",
                                     (schema.operator, schema.failure, text, " ".join(skeleton), time.time()))
            if cursor.lastrowid is None:
                raise StoreError(f"{self.path}: the episode was not stored")
            self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (f"planning:{cursor.lastrowid}",
                                                                           repr(planning_seconds)))
            return cursor.lastrowid

    def record_use(self, episode_id: int, success: bool, match_seconds: float) -> None:
        """Account one use: a success saves the planning time the episode cost when it was learned."""
        with self._transaction():
            row = self.db.execute("SELECT value FROM meta WHERE key=?", (f"planning:{episode_id}",)).fetchone()
            saved = float(row[0]) if row and success else 0.0
            self.db.execute("UPDATE episodes SET uses = uses + 1, successes = successes + ?, saved = saved + ?, "
                            "match = match + ? WHERE id=?", (int(success), saved, match_seconds, episode_id))

    def forget(self, episode_id: int) -> bool:
        with self._transaction():
            gone = self.db.execute("DELETE FROM episodes WHERE id=?", (episode_id,)).rowcount
            self.db.execute("DELETE FROM meta WHERE key=?", (f"planning:{episode_id}",))
        return bool(gone)

    def forget_unprofitable(self, min_uses: int = 3) -> list[int]:
        """Forget the schemas tried at least `min_uses` times that never succeeded or cost more to
        match than they saved."""
        rows = self.db.execute("SELECT id FROM episodes WHERE uses >= ? AND (successes = 0 OR saved < match)",
                               (min_uses,)).fetchall()
        for (episode_id,) in rows:
            self.forget(episode_id)
        return [r[0] for r in rows]

    # ------------------------------------------------------------ reading
    def candidates(self, operator: str, failure: str) -> list[Episode]:
        """The schemas of a failed operator and failure class, the most successful first."""
        rows = self.db.execute("SELECT * FROM episodes WHERE failed_operator=? AND failure=? "
                               "ORDER BY successes DESC, id", (operator, failure)).fetchall()
        return [self._episode(r) for r in rows]

    def get(self, episode_id: int) -> Episode | None:
        row = self.db.execute("SELECT * FROM episodes WHERE id=?", (episode_id,)).fetchone()
        return self._episode(row) if row else None

    def all(self) -> list[Episode]:
        return [self._episode(r) for r in self.db.execute("SELECT * FROM episodes ORDER BY id")]

    def __len__(self) -> int:
        return self.db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]

    def _episode(self, row: tuple[Any, ...]) -> Episode:
        episode_id, _, failure, text, skeleton, uses, successes, saved, match, created = row
        schema = self._schemas.get((episode_id, text))
        if schema is None:
            try:
                schema = self._schemas[episode_id, text] = Schema.from_text(text)
            except Exception as error:  # a schema this version cannot read: say which
                raise StoreError(f"{self.path}: episode {episode_id} does not read as a schema: {error}") from None
        return Episode(episode_id, schema, failure, skeleton, uses, successes, saved, match, created)


class _Transaction:
    def __init__(self, db: sqlite3.Connection) -> None:
        self.db = db

    def __enter__(self) -> sqlite3.Connection:
        self.db.execute("BEGIN IMMEDIATE")
        return self.db

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        self.db.execute("COMMIT" if kind is None else "ROLLBACK")
        return False
