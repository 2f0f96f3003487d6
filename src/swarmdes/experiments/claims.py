"""The claims of a campaign driver on a shared result store (docs/campaigns.md).

A driver claims a run before it starts it (:meth:`ResultStore.claim
<swarmdes.experiments.store.ResultStore.claim>`); :class:`ClaimLease` renews its claims
with a heartbeat on its own connection and releases them on exit, and
:func:`is_stale` tells a claim another driver may take over: one whose heartbeat is
older than the lease, or whose owner is a dead process of this machine.
"""

from __future__ import annotations

import os
import socket
import sqlite3
import threading
import time
import uuid
from pathlib import Path
from typing import Protocol

__all__ = ["CLAIM_LEASE_S", "ClaimLease", "is_stale"]


class _ClaimingStore(Protocol):
    """What a lease needs of its store (a ``ResultStore``, which imports this module)."""

    path: Path

    def claim(self, key: str, owner: str, lease_s: float) -> bool: ...

    def release(self, owner: str) -> int: ...


#: Seconds a claim lives without a heartbeat of its driver (which beats every quarter).
CLAIM_LEASE_S = 300.0


def is_stale(owner: str, heartbeat: float, now: float, lease_s: float) -> bool:
    """A claim whose driver stopped beating, or is a dead process of this machine."""
    if now - heartbeat > lease_s:
        return True
    host, _, rest = owner.partition(":")
    pid_text = rest.split(":", 1)[0]
    if host != socket.gethostname() or not pid_text.isdigit():
        return False
    try:
        os.kill(int(pid_text), 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


class ClaimLease:
    """The claims of one driver: its ``owner`` name, a heartbeat thread that renews
    them every quarter of the lease (on its own connection), and their release on exit.
    """

    def __init__(self, store: _ClaimingStore, lease_s: float = CLAIM_LEASE_S) -> None:
        self.store = store
        self.lease_s = lease_s
        self.owner = f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:12]}"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, name="store-heartbeat", daemon=True)

    def claim(self, key: str) -> bool:
        return self.store.claim(key, self.owner, self.lease_s)

    def _beat(self) -> None:
        db = sqlite3.connect(str(self.store.path), timeout=60.0, isolation_level=None)
        try:
            while not self._stop.wait(self.lease_s / 4):
                try:
                    db.execute(
                        "UPDATE claims SET heartbeat = ? WHERE owner = ?", (time.time(), self.owner)
                    )
                except sqlite3.Error:  # pragma: no cover - busy beyond the timeout
                    pass
        finally:
            db.close()

    def __enter__(self) -> ClaimLease:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.store.release(self.owner)
