"""The campaign result store: one SQLite file, one row per finished run.

Contract (issue 6, "Campaigns beyond the paper"):

- A run is keyed by :func:`spec_key`, a stable hash of its scenario spec, so the
  same spec always lands on the same row whatever the campaign called it.
- A row is inserted and committed as soon as its run finishes, in its own
  transaction; a campaign killed at any moment (even with SIGKILL) leaves every
  finished run in the file, and SQLite's journal rolls back a half-written one.
- Resuming asks :meth:`ResultStore.done_keys` and runs only the rest; the primary
  key makes a duplicate row impossible.
- The file carries its schema version in a ``meta`` table, and the layout (every
  table and its columns) is checked when the store is opened, before anything is
  written. A store of another version or layout, or a file that is not a swarmdes
  store, is refused with a :class:`~swarmdes.des.errors.ModelError` and left
  untouched: never migrated, never overwritten.
- Every row carries a checksum (SHA-256 of its stored values), verified on every
  read. A row that fails it counts as not done (it runs again, and its next result
  replaces it) and is reported with a :class:`StoreWarning`.
- Several drivers, on one machine or on several sharing the file, can run one
  campaign: a run is *claimed* (:meth:`ResultStore.claim`) in a transaction before
  it is simulated, so no run is done twice, and a claim is released when its row is
  stored, when its driver stops, or when its driver's heartbeat stops (the claim's
  lease runs out, or, on the same machine, the driver's process is gone).
- A new store is created in one transaction under SQLite's write lock, so drivers
  started at once on a new file all open the same store.

Only the processes that drive a campaign write; workers return rows to them.
"""

from __future__ import annotations

import hashlib
import json
import math
import sqlite3
import time
import warnings
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..des.errors import ModelError
from ..foundation.errors import SwarmdesWarning
from .claims import CLAIM_LEASE_S, ClaimLease, is_stale

__all__ = [
    "SCHEMA_VERSION",
    "STORE_KIND",
    "CLAIM_LEASE_S",
    "ResultStore",
    "StoreWarning",
    "ClaimLease",
    "spec_key",
    "canonical_spec",
]

#: Bump when a table or a column changes meaning; old files are then refused.
#: Version 2 added the row checksum and the claims of shared drivers; version 3 the
#: columns of several lost drones (lost_count, lost, separation_violations,
#: min_separation_ratio, unsafe_entries) and the relaxed recoverability columns
#: ``saved`` and ``expected_kinds`` (issue 12).
SCHEMA_VERSION = 3
#: The ``kind`` written to ``meta``: tells a swarmdes store from any other SQLite file.
STORE_KIND = "swarmdes-campaign-store"
#: Spec fields that do not change what a run computes, so they stay out of its key.
_NOT_IN_KEY = ("name", "gui")

_RUN_COLUMNS: tuple[tuple[str, str], ...] = (
    ("key", "TEXT PRIMARY KEY NOT NULL"),
    ("campaign", "TEXT NOT NULL"),
    ("idx", "INTEGER NOT NULL"),
    ("name", "TEXT NOT NULL"),
    ("status", "TEXT NOT NULL"),  # ok | failed | error
    ("ok", "INTEGER NOT NULL"),
    ("recoverable", "INTEGER"),
    ("stalled", "INTEGER"),
    ("rejoined", "INTEGER"),
    ("lost_drone", "INTEGER"),
    ("recovery_time_s", "REAL"),
    ("secondary_time_s", "REAL"),
    ("violations", "INTEGER"),
    ("violation_kinds", "TEXT"),  # JSON list
    ("moves", "TEXT"),  # JSON list
    ("reason", "TEXT"),
    ("error", "TEXT"),
    ("min_separation_m", "REAL"),
    ("sim_seconds", "REAL"),
    ("cpu_seconds", "REAL"),
    # A relaxed question's verdict on the lost drone's true start (NULL: strict), and
    # the kinds of the expected consequences of an abandoned start (docs/relaxed.md).
    ("saved", "INTEGER"),
    ("expected_kinds", "TEXT"),  # JSON list
    ("wall_seconds", "REAL"),
    ("lost_count", "INTEGER"),
    ("lost", "TEXT"),  # JSON list: one object per lost drone (records.flatten_run)
    ("separation_violations", "INTEGER"),
    ("min_separation_ratio", "REAL"),
    ("unsafe_entries", "INTEGER"),
    ("worker", "TEXT"),
    ("finished_at", "REAL NOT NULL"),
    ("axes", "TEXT NOT NULL"),  # JSON object: the sweep value of every axis
    ("spec", "TEXT NOT NULL"),  # JSON: ScenarioSpec.to_dict()
    ("checksum", "TEXT NOT NULL"),  # SHA-256 of every other column's stored value
)
#: Every table of the layout and its columns, in order (checked when a store opens).
_LAYOUT: dict[str, tuple[str, ...]] = {
    "meta": ("key", "value"),
    "runs": tuple(n for n, _ in _RUN_COLUMNS),
    "campaigns": ("name", "spec", "runs", "updated"),
    "plan": ("campaign", "idx", "key", "axes"),
    "claims": ("key", "owner", "heartbeat"),
}


class StoreWarning(SwarmdesWarning):
    """A store row failed its checksum: it is treated as not done and runs again."""


_JSON_COLUMNS = ("violation_kinds", "expected_kinds", "moves", "axes", "spec", "lost")
_BOOL_COLUMNS = ("ok", "recoverable", "stalled", "rejoined", "saved")


def canonical_spec(spec_dict: Mapping[str, Any]) -> str:
    """The JSON text a spec is hashed from: sorted keys, no whitespace, no cosmetic fields."""
    data = {k: v for k, v in spec_dict.items() if k not in _NOT_IN_KEY}
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)


def spec_key(spec: Any) -> str:
    """A stable 16-hex-digit key of a scenario spec (a ``ScenarioSpec`` or its ``to_dict()``).

    SHA-256 of :func:`canonical_spec`; independent of Python's hash seed, the process
    and the machine. ``name`` and ``gui`` are left out: they do not change the run.
    """
    data = spec if isinstance(spec, Mapping) else spec.to_dict()
    return hashlib.sha256(canonical_spec(data).encode("utf-8")).hexdigest()[:16]


class ResultStore:
    """A SQLite result store; use as a context manager or call :meth:`close`.

    ``create=False`` refuses a missing file instead of starting an empty store (what
    a report wants). A new store is initialised in one transaction.
    """

    def __init__(self, path: str | Path, create: bool = True) -> None:
        self.path = Path(path)
        if self.path.is_dir():
            raise ModelError(f"store {self.path} is a directory, not a SQLite file")
        exists = self.path.exists() and self.path.stat().st_size > 0
        if not exists and not create:
            what = "is empty" if self.path.exists() else "does not exist"
            raise ModelError(f"store {self.path} {what}")
        if not exists and not self.path.parent.is_dir():
            raise ModelError(f"store {self.path}: directory {self.path.parent} does not exist")
        try:
            self._db = sqlite3.connect(str(self.path), timeout=60.0, isolation_level=None)
        except sqlite3.Error as err:
            raise ModelError(f"store {self.path}: cannot open: {err}") from None
        self._warned: set[str] = set()
        try:
            self._open(exists)
        except sqlite3.DatabaseError:
            self._db.close()
            raise ModelError(
                f"store {self.path} is not a SQLite database; refusing to overwrite it"
            ) from None
        except BaseException:
            self._db.close()
            raise

    def _open(self, existed: bool) -> None:
        """Check an existing store, or create a new one, under the write lock.

        Two drivers opening a new file at once both see it empty; the one that takes
        the lock first creates the tables, the other then finds and checks them.
        Nothing is written to a file that already has tables before they are checked.
        """
        self._db.execute("BEGIN IMMEDIATE")
        try:
            tables = {
                r[0]
                for r in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
            }
            if tables or existed:
                self._check_existing(tables)
            else:
                self._initialise()
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    # -- opening -----------------------------------------------------------------------

    def _check_existing(self, tables: set[str]) -> None:
        if "meta" not in tables:
            raise ModelError(
                f"store {self.path} is not a swarmdes result store (no meta "
                "table); refusing to overwrite it"
            )
        meta = dict(self._db.execute("SELECT key, value FROM meta").fetchall())
        if meta.get("kind") != STORE_KIND:
            raise ModelError(
                f"store {self.path} is not a swarmdes result store (kind "
                f"{meta.get('kind')!r}); refusing to overwrite it"
            )
        version = meta.get("schema_version")
        if version != str(SCHEMA_VERSION):
            raise ModelError(
                f"store {self.path} has schema version {version}, expected "
                f"{SCHEMA_VERSION}; it is left untouched (use a new --store)"
            )
        for table, columns in _LAYOUT.items():
            found = tuple(r[1] for r in self._db.execute(f"PRAGMA table_info({table})"))
            if found != columns:
                missing = [c for c in columns if c not in found]
                extra = [c for c in found if c not in columns]
                detail = (
                    "missing"
                    if not found
                    else ", ".join(
                        [
                            *(f"no column {c}" for c in missing),
                            *(f"extra column {c}" for c in extra),
                        ]
                        or ["columns in another order"]
                    )
                )
                raise ModelError(
                    f"store {self.path} has another layout (table {table}: {detail}); "
                    "it is left untouched (use a new --store)"
                )

    def _initialise(self) -> None:
        cols = ",\n  ".join(f"{name} {decl}" for name, decl in _RUN_COLUMNS)
        self._db.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
        self._db.executemany(
            "INSERT INTO meta VALUES (?, ?)",
            [
                ("kind", STORE_KIND),
                ("schema_version", str(SCHEMA_VERSION)),
                ("created", _now_iso()),
            ],
        )
        self._db.execute(f"CREATE TABLE runs (\n  {cols}\n)")
        self._db.execute("CREATE INDEX runs_campaign ON runs (campaign, idx)")
        self._db.execute(
            "CREATE TABLE campaigns (name TEXT PRIMARY KEY, spec TEXT NOT NULL, "
            "runs INTEGER NOT NULL, updated REAL NOT NULL)"
        )
        # A campaign's plan: which run keys it is made of, with its own axis values
        # (a run shared by two campaigns is stored once and belongs to both).
        self._db.execute(
            "CREATE TABLE plan (campaign TEXT NOT NULL, idx INTEGER NOT NULL, "
            "key TEXT NOT NULL, axes TEXT NOT NULL, PRIMARY KEY (campaign, idx))"
        )
        self._db.execute("CREATE INDEX plan_key ON plan (key)")
        # Runs being simulated by some driver (see claim): owner is host:pid:token.
        self._db.execute(
            "CREATE TABLE claims (key TEXT PRIMARY KEY, owner TEXT NOT NULL, "
            "heartbeat REAL NOT NULL)"
        )
        self._db.execute("CREATE INDEX claims_owner ON claims (owner)")

    def _transaction(self) -> _Transaction:
        return _Transaction(self._db)

    # -- writing -----------------------------------------------------------------------

    def register_campaign(
        self, name: str, spec_text: str, plan: Sequence[tuple[int, str, Mapping[str, Any]]]
    ) -> None:
        """Record (or replace) a campaign: its spec text and its plan of ``(idx, key, axes)``."""
        with self._transaction():
            self._db.execute(
                "INSERT INTO campaigns VALUES (?, ?, ?, ?) ON CONFLICT(name) DO UPDATE SET "
                "spec = excluded.spec, runs = excluded.runs, updated = excluded.updated",
                (name, spec_text, len(plan), time.time()),
            )
            self._db.execute("DELETE FROM plan WHERE campaign = ?", (name,))
            self._db.executemany(
                "INSERT INTO plan VALUES (?, ?, ?, ?)",
                [(name, idx, key, _strict_json(axes, where="axes")) for idx, key, axes in plan],
            )

    def put(self, row: Mapping[str, Any]) -> bool:
        """Insert one finished run, release its claim and commit; ``False`` if its key
        was already stored (with a good checksum).

        ``row`` holds the columns of the ``runs`` table (missing optional ones are NULL;
        the checksum is computed here). The first good result of a key wins: a resumed
        campaign never duplicates it, and a row that failed its checksum is replaced.
        """
        names = [name for name, _ in _RUN_COLUMNS]
        unknown = set(row) - set(names) - {"checksum"}
        if unknown:
            raise ModelError(
                f"store {self.path}: unknown run column(s) {', '.join(sorted(unknown))}"
            )
        missing = [
            n
            for n, decl in _RUN_COLUMNS
            if "NOT NULL" in decl and n not in ("finished_at", "checksum") and row.get(n) is None
        ]
        if missing:
            raise ModelError(f"store {self.path}: run row without {', '.join(missing)}")
        values = []
        for name, decl in _RUN_COLUMNS[:-1]:
            v = row.get(name)
            if name == "finished_at" and v is None:
                v = time.time()
            if name in _JSON_COLUMNS and v is not None:
                v = _strict_json(v, sort_keys=name == "spec", where=f"store {self.path}: {name}")
            if name in _BOOL_COLUMNS and v is not None:
                v = int(bool(v))
            values.append(_stored(decl, v))
        values.append(_checksum(values))
        marks = ", ".join("?" for _ in names)
        key = row["key"]
        with self._transaction():
            old = self._db.execute(
                f"SELECT {', '.join(names)} FROM runs WHERE key = ?", (key,)
            ).fetchone()
            if old is not None and _checksum(old[:-1]) == old[-1]:
                self._db.execute("DELETE FROM claims WHERE key = ?", (key,))
                return False
            if old is not None:
                self._db.execute("DELETE FROM runs WHERE key = ?", (key,))
            self._db.execute(f"INSERT INTO runs ({', '.join(names)}) VALUES ({marks})", values)
            self._db.execute("DELETE FROM claims WHERE key = ?", (key,))
        return True

    def delete(self, keys: Iterable[str]) -> int:
        """Remove runs by key (used to retry errored runs); returns how many went."""
        keys = list(keys)
        with self._transaction():
            cur = self._db.executemany("DELETE FROM runs WHERE key = ?", [(k,) for k in keys])
        return cur.rowcount

    # -- reading -----------------------------------------------------------------------

    def done_keys(
        self, campaign: str | None = None, statuses: Iterable[str] | None = None
    ) -> set[str]:
        """Keys of stored runs with a good checksum (of one campaign, of some statuses,
        or all); a row that fails its checksum is not done (:class:`StoreWarning`)."""
        names = [n for n, _ in _RUN_COLUMNS]
        sql, args = f"SELECT {', '.join(names)} FROM runs", []
        where = []
        if campaign is not None:
            where.append("campaign = ?")
            args.append(campaign)
        if statuses is not None:
            st = list(statuses)
            where.append(f"status IN ({', '.join('?' for _ in st)})")
            args.extend(st)
        if where:
            sql += " WHERE " + " AND ".join(where)
        return {r[0] for r in self._db.execute(sql, args) if self._intact(r)}

    def _intact(self, values: Sequence[Any]) -> bool:
        """True when a full ``runs`` row matches its checksum; warns once per bad key."""
        if _checksum(values[: len(_RUN_COLUMNS) - 1]) == values[len(_RUN_COLUMNS) - 1]:
            return True
        key = str(values[0])
        if key not in self._warned:
            self._warned.add(key)
            warnings.warn(
                f"store {self.path}: run {key} failed its checksum (the row was cut "
                "short or edited); it is treated as not done and will run again",
                StoreWarning,
                stacklevel=3,
            )
        return False

    def corrupt_keys(self) -> set[str]:
        """Keys of stored rows that fail their checksum (without warning)."""
        names = [n for n, _ in _RUN_COLUMNS]
        return {
            r[0]
            for r in self._db.execute(f"SELECT {', '.join(names)} FROM runs")
            if _checksum(r[:-1]) != r[-1]
        }

    def count(self, campaign: str | None = None) -> int:
        if campaign is None:
            return int(self._db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
        return int(
            self._db.execute(
                "SELECT COUNT(*) FROM runs WHERE campaign = ?", (campaign,)
            ).fetchone()[0]
        )

    def campaigns(self) -> list[dict[str, Any]]:
        """Registered campaigns: name, spec text (JSON), planned runs, stored runs."""
        out = []
        for name, spec, runs, updated in self._db.execute(
            "SELECT name, spec, runs, updated FROM campaigns ORDER BY name"
        ).fetchall():
            stored = self._db.execute(
                "SELECT COUNT(*) FROM plan JOIN runs ON runs.key = plan.key "
                "WHERE plan.campaign = ?",
                (name,),
            ).fetchone()[0]
            out.append(
                {
                    "name": name,
                    "spec": spec,
                    "runs": runs,
                    "updated": updated,
                    "stored": int(stored),
                }
            )
        return out

    def campaign_rows(self, name: str) -> list[dict[str, Any]]:
        """The stored runs of campaign ``name`` in plan order, with that campaign's
        ``idx`` and ``axes`` (whichever campaign ran them first)."""
        names = [n for n, _ in _RUN_COLUMNS]
        sql = (
            f"SELECT {', '.join('runs.' + n for n in names)}, plan.idx, plan.axes FROM plan "
            "JOIN runs ON runs.key = plan.key WHERE plan.campaign = ? ORDER BY plan.idx"
        )
        out = []
        for values in self._db.execute(sql, (name,)):
            if not self._intact(values[:-2]):
                continue
            d = self._decode(names, values[:-2])
            d["idx"], d["axes"] = values[-2], json.loads(values[-1])
            out.append(d)
        return out

    def rows(self, campaign: str | None = None) -> list[dict[str, Any]]:
        """Every stored run (of one campaign), in campaign order, JSON columns decoded."""
        return list(self.iter_rows(campaign))

    def iter_rows(self, campaign: str | None = None) -> Iterator[dict[str, Any]]:
        names = [name for name, _ in _RUN_COLUMNS]
        sql = f"SELECT {', '.join(names)} FROM runs"
        args: tuple[str, ...] = ()
        if campaign is not None:
            sql += " WHERE campaign = ?"
            args = (campaign,)
        sql += " ORDER BY campaign, idx"
        for values in self._db.execute(sql, args):
            if self._intact(values):
                yield self._decode(names, values)

    @staticmethod
    def _decode(names: Sequence[str], values: Sequence[Any]) -> dict[str, Any]:
        d = dict(zip(names, values, strict=True))
        d.pop("checksum", None)
        for name in _JSON_COLUMNS:
            if d[name] is not None:
                d[name] = json.loads(d[name])
        for name in _BOOL_COLUMNS:
            if d[name] is not None:
                d[name] = bool(d[name])
        return d

    # -- claims (several drivers on one store) ---------------------------------------------

    def claim(self, key: str, owner: str, lease_s: float = CLAIM_LEASE_S) -> bool:
        """Claim run ``key`` for ``owner`` in one transaction; ``False`` if it is done
        (with a good checksum) or claimed by a live driver.

        A claim is taken over when its heartbeat is older than ``lease_s`` or when its
        owner is a process of this machine that no longer exists.
        """
        names = [n for n, _ in _RUN_COLUMNS]
        now = time.time()
        with self._transaction():
            row = self._db.execute(
                f"SELECT {', '.join(names)} FROM runs WHERE key = ?", (key,)
            ).fetchone()
            if row is not None and _checksum(row[:-1]) == row[-1]:
                return False
            held = self._db.execute(
                "SELECT owner, heartbeat FROM claims WHERE key = ?", (key,)
            ).fetchone()
            taken = held is not None and held[0] != owner
            if taken and not is_stale(held[0], held[1], now, lease_s):
                return False
            self._db.execute(
                "INSERT INTO claims VALUES (?, ?, ?) ON CONFLICT(key) DO UPDATE SET "
                "owner = excluded.owner, heartbeat = excluded.heartbeat",
                (key, owner, now),
            )
        return True

    def release(self, owner: str, keys: Iterable[str] | None = None) -> int:
        """Drop the claims of ``owner`` (all, or those of ``keys``); how many went."""
        with self._transaction():
            if keys is None:
                cur = self._db.execute("DELETE FROM claims WHERE owner = ?", (owner,))
            else:
                cur = self._db.executemany(
                    "DELETE FROM claims WHERE owner = ? AND key = ?", [(owner, k) for k in keys]
                )
        return cur.rowcount

    def heartbeat(self, owner: str) -> None:
        """Renew every claim of ``owner``."""
        with self._transaction():
            self._db.execute(
                "UPDATE claims SET heartbeat = ? WHERE owner = ?", (time.time(), owner)
            )

    def claimed_keys(self) -> set[str]:
        """Keys claimed by some driver and not stored yet."""
        return {r[0] for r in self._db.execute("SELECT key FROM claims")}

    def meta(self) -> dict[str, str]:
        return dict(self._db.execute("SELECT key, value FROM meta").fetchall())

    # -- lifetime ----------------------------------------------------------------------

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _Transaction:
    """``BEGIN IMMEDIATE`` ... ``COMMIT`` (or ``ROLLBACK`` on any exception)."""

    def __init__(self, db: sqlite3.Connection) -> None:
        self.db = db

    def __enter__(self) -> None:
        self.db.execute("BEGIN IMMEDIATE")

    def __exit__(self, exc_type: object, *rest: object) -> None:
        self.db.execute("ROLLBACK" if exc_type is not None else "COMMIT")


def _now_iso() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def _stored(decl: str, value: Any) -> Any:
    """``value`` as SQLite gives it back from a column of type ``decl`` (REAL columns
    return floats, and NaN or an infinity is no number: NULL), so the checksum of what
    is written is the checksum of what is read."""
    if value is None:
        return None
    if decl.startswith("REAL") and isinstance(value, int | float):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def _checksum(values: Sequence[Any]) -> str:
    """SHA-256 of a row's stored values, in column order (strict JSON of the list)."""
    text = json.dumps(list(values), separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _strict_json(value: Any, sort_keys: bool = False, where: str = "") -> str:
    """Strict JSON text (no NaN or Infinity, which JSON has not)."""
    try:
        return json.dumps(value, sort_keys=sort_keys, allow_nan=False)
    except ValueError as err:
        raise ModelError(f"{where}: not strict JSON: {err}") from None
