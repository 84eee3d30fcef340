"""almostsure: almost-sure parity and LTL objectives in POMDPs under finite-memory controllers.

The package is the application layer: the library API (this module) and the command line
(:mod:`almostsure.cli`), above the engines :mod:`almostsure.explicit` and
:mod:`almostsure.symbolic` and the readers of :mod:`almostsure.frontend`.
"""

__version__ = "0.1.0"
