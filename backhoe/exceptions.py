"""Exceptions raised by backhoe.

Every error a user can cause is a :class:`BackhoeError`.  Subclasses carry
the offending values as attributes and build a one-line message that says
what was wrong and what was expected, so that the CLI can print it as is.
"""

from __future__ import annotations


class BackhoeError(Exception):
    """Base class of every error caused by user input."""


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


MISSING = _Missing()  # the value of a field that is absent


class ParameterError(BackhoeError, ValueError):
    """A parameter set or file field is missing, unknown or out of range.

    Attributes
    ----------
    field : str
        Dotted path of the field, e.g. ``"links.boom.mass"``.
    value : object
        The value found (:data:`MISSING` when the field is absent).
    expected : str
        What would have been accepted.
    path : str or None
        The parameter file, when the set came from one.
    """

    def __init__(self, field: str, value: object, expected: str, path=None):
        self.field, self.value, self.expected, self.path = field, value, expected, path
        shown = "missing" if value is MISSING else ("null" if value is None else repr(value))
        where = f"parameter file {path}: " if path else ""
        super().__init__(f"{where}{field}: got {shown}, expected {expected}")

    def in_file(self, path) -> "ParameterError":
        """The same error, naming the file it came from."""
        return ParameterError(self.field, self.value, self.expected, str(path))


class ParameterFileError(BackhoeError, OSError):
    """A parameter file cannot be read or parsed."""

    def __init__(self, path: str, reason: str):
        self.path, self.reason = path, reason
        super().__init__(f"parameter file {path}: {reason}")


class URDFError(BackhoeError, ValueError):
    """A URDF cannot be read, or does not describe a supported chain."""

    def __init__(self, source: str, reason: str):
        self.source, self.reason = source, reason
        super().__init__(f"URDF {source}: {reason}")


class StateError(BackhoeError, ValueError):
    """A joint state (q, v, a) or a force has the wrong shape or values."""

    def __init__(self, name: str, value: object, expected: str):
        self.name, self.value, self.expected = name, value, expected
        super().__init__(f"{name}: got {value}, expected {expected}")



class UnknownNameError(BackhoeError, KeyError):
    """A preset, method or frame name that does not exist."""

    def __init__(self, kind: str, name: str, available):
        self.kind, self.name, self.available = kind, name, tuple(available)
        super().__init__(
            f"unknown {kind} {name!r}; available: {', '.join(self.available)}")

    def __str__(self) -> str:  # KeyError would add quotes around the message
        return self.args[0]


class UnphysicalModelError(BackhoeError, ValueError):
    """Refusal to write a URDF from a physically inconsistent model."""

    def __init__(self, findings):
        self.findings = tuple(findings)
        lines = "; ".join(str(f) for f in self.findings)
        super().__init__(
            f"refusing to write a URDF from a physically inconsistent model "
            f"({lines}); pass --allow-unphysical (allow_unphysical=True) to write it anyway")
