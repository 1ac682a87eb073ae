"""The version of backhoe: the one place it is written (pyproject.toml reads it without importing)."""

__version__ = "0.1.0"
