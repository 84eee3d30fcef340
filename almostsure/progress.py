"""A one-line progress display on stderr (rich), shown only on a terminal.

It also remembers the current phase and the sizes reported so far, so that a run stopped by a
limit can say where it was.
"""

from __future__ import annotations

from types import TracebackType

from rich.console import Console
from rich.status import Status


class ProgressDisplay:
    """``update(phase, stats)`` from the engines; a context manager around the run."""

    def __init__(self, enabled: bool) -> None:
        self.console = Console(stderr=True)
        self.enabled = enabled and self.console.is_terminal
        self.phase = "start"
        self.stats: dict[str, int] = {}
        self._status: Status | None = None

    def __enter__(self) -> "ProgressDisplay":
        if self.enabled:
            self._status = self.console.status("starting")
            self._status.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._status is not None:
            self._status.stop()

    def update(self, phase: str, stats: dict[str, int]) -> None:
        self.phase = phase
        self.stats = dict(stats)
        if self._status is not None:
            sizes = ", ".join(f"{k} {v}" for k, v in stats.items())
            self._status.update(f"{phase}... {sizes}")
