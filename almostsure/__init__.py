"""almostsure: almost-sure parity and LTL objectives in POMDPs under finite-memory controllers.

The package is the application layer: the library API (this module) and the command line
(:mod:`almostsure.cli`), above the engines :mod:`almostsure.explicit` and
:mod:`almostsure.symbolic` and the readers of :mod:`almostsure.frontend`.
"""

__version__ = "0.1.0"

from .api import (ENGINES, Request, Result, Simulation, Verification, WitnessRejected, check,
                  choose_engine, simulation, solve, verify)

__all__ = ["ENGINES", "Request", "Result", "Simulation", "Verification", "WitnessRejected",
           "check", "choose_engine", "simulation", "solve", "verify", "__version__"]
