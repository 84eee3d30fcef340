"""Deterministic omega-automata: Emerson-Lei automata, the Zielonka-tree conversion to min-even
parity, clean-up, exact comparison, and HOA input/output (README.md of this folder)."""

from almostsure.frontend.automata.cleanup import minimize
from almostsure.frontend.automata.emerson_lei import (Acc, AndAcc, ELAutomaton, FalseAcc, Fin, Inf, Letter,
                                           OrAcc, TrueAcc, all_letters)
from almostsure.frontend.automata.hoa import parse_hoa, parse_hoa_stream, read_hoa, write_hoa
from almostsure.frontend.automata.parity import Lasso, accepts_lasso, are_equivalent, counterexample
from almostsure.frontend.automata.zielonka import to_parity

__all__ = ["Acc", "AndAcc", "ELAutomaton", "FalseAcc", "Fin", "Inf", "Lasso", "Letter", "OrAcc",
           "TrueAcc", "accepts_lasso", "all_letters", "are_equivalent", "counterexample",
           "minimize", "parse_hoa", "parse_hoa_stream", "read_hoa", "to_parity", "write_hoa"]
