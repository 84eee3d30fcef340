"""almostsure: almost-sure parity and LTL objectives in POMDPs under finite-memory controllers.

The package is the application layer: the library API (:mod:`almostsure.api`, whose names
are importable from here) and the command line (:mod:`almostsure.cli`), above the engines
:mod:`almostsure.explicit` and :mod:`almostsure.symbolic` and the readers of
:mod:`almostsure.frontend`.  The API is imported on first use, so that the command starts
quickly.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

__all__ = ["ENGINES", "Request", "Result", "Simulation", "Verification", "WitnessRejected",
           "check", "choose_engine", "simulation", "solve", "verify", "__version__", "entry"]


def __getattr__(name: str) -> Any:
    """The API's names (PEP 562), imported when first asked for."""
    if name in __all__ and name not in ("__version__", "entry"):
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'almostsure' has no attribute {name!r}")


def entry() -> int:
    """The console script: the command line, with signals during start-up handled."""
    from .frontend.exits import entry as guarded

    def load_main() -> Any:
        from .cli import main
        return main

    return guarded(load_main)
