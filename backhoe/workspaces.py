"""Scratch state lent to one caller at a time: the one workspace pool every backend uses.

A backend's work arrays (Lagrange-Euler's and Newton-Euler's chunk buffers,
Pinocchio's ``Data`` and external-force vector) are written during a call.
Shared between two threads, one thread's numbers end up in the other's
result, silently.  So a call *takes* a workspace out of the pool, works in
it alone, and *gives* it back in a ``finally`` clause: a thread that finds
no free workspace builds its own.  Reuse matters for speed (fresh buffers
of a few hundred kB cost page faults; a fresh Pinocchio ``Data`` costs more
than the dynamics of one state), so the pool keeps a few free ones per key.

What is shared between callers is derived data that nobody writes (a
chain's constants, a parsed Pinocchio model): see
:meth:`backhoe.model.chain.Chain.derived`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

K = TypeVar("K", bound=Hashable)  # what a workspace is made for (e.g. a chunk size)
W = TypeVar("W")  # a workspace


class WorkspacePool(Generic[K, W]):
    """Workspaces by key, each lent to one caller at a time.

    Parameters
    ----------
    build : callable
        ``build(key)`` makes a new workspace for ``key`` (e.g. a chunk size).
    max_keys : int
        Keys with free workspaces kept at once; past that the pool starts
        again empty (a caller running through many batch sizes does not
        grow it without bound).
    per_key : int
        Free workspaces kept per key (about the number of threads that use
        one key at once).

    Use ``work = pool.take(key)`` then ``try: ... finally: pool.give(key, work)``.
    """

    def __init__(self, build: Callable[[K], W], max_keys: int = 8, per_key: int = 2):
        self._build = build
        self._max_keys, self._per_key = max_keys, per_key
        self._free: dict[K, list[W]] = {}
        self._lock = threading.Lock()

    def take(self, key: K) -> W:
        """A workspace for ``key`` that no other caller holds: a free one, else a new one."""
        with self._lock:
            free = self._free.get(key)
            if free:
                return free.pop()
        return self._build(key)

    def give(self, key: K, work: W) -> None:
        """Hand ``work`` back; the caller must not touch it afterwards."""
        with self._lock:
            if key not in self._free and len(self._free) >= self._max_keys:
                self._free.clear()
            free = self._free.setdefault(key, [])
            if len(free) < self._per_key:
                free.append(work)

    def free_count(self, key: K) -> int:
        """How many free workspaces the pool holds for ``key`` (for tests)."""
        with self._lock:
            return len(self._free.get(key, ()))
