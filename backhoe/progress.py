"""A status line for long commands: on stderr, only when it is a terminal."""

from __future__ import annotations

import sys


class Progress:
    """One self-overwriting status line on a stream (default stderr), only when it is a terminal.

    ``Progress(enabled=False)`` is silent; ``enabled=None`` (the default)
    asks the stream whether it is a terminal.
    """

    def __init__(self, stream=None, enabled=None):
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty and isatty()) if enabled is None else bool(enabled)
        self._shown = False

    def __call__(self, text: str) -> None:
        if self.enabled:
            self.stream.write("\r\x1b[K" + text)
            self.stream.flush()
            self._shown = True

    def done(self) -> None:
        """Clear the line, if anything was shown."""
        if self.enabled and self._shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self._shown = False

