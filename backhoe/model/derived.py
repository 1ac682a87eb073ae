"""The one cache of derived data: what a backend or a layer computes from a frozen model, once.

Backends derive constants from a chain (Lagrange-Euler's aligned inertias,
Newton-Euler's recursion maps, the closed form's coefficient tables, the
Pinocchio model parsed from the URDF, the linkage geometry).  They are kept
here, on the object they are derived from, keyed by the function that
builds them: they live exactly as long as that object, there is one rule
for all of them, and a changed model (a new object) starts with none.

Derived data is shared by every caller of the model, so it must never be
written after it is built; per-call scratch state goes in a
:class:`backhoe.workspaces.WorkspacePool` instead.
"""

from __future__ import annotations


class DerivedData:
    """Values derived from one owner, built on first use.

    Two threads asking at once may both build a value; one of the two is
    kept and both get it (``dict.setdefault`` is atomic), which is harmless
    because a builder is a pure function of the owner.
    """

    __slots__ = ("_values",)

    def __init__(self) -> None:
        self._values: dict = {}

    def get(self, owner, build, args: tuple = ()):
        """``build(owner, *args)``, from the cache when it was built before."""
        key = (build, args)
        try:
            return self._values[key]
        except KeyError:
            pass
        return self._values.setdefault(key, build(owner, *args))

    def __repr__(self) -> str:
        return f"DerivedData({len(self._values)} values)"
