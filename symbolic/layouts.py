"""The table of the BDD engine's layouts (how belief supports are kept), without importing
the engine: the command line lists them and the solver dispatches on them.

*full*, *hybrid* and *sets* list the reachable supports (``supports.py``); *antichain* never
lists them (``antichain.py``, reachability and Büchi objectives only); *auto* chooses
(``solver.choose_layout``).
"""

SUPPORT_LAYOUTS = ("hybrid", "full", "sets")
"""The layouts that list supports; hybrid and full also number positions for the guesses."""

GUESS_LAYOUTS = ("hybrid", "full")

LAYOUTS = ("auto", *SUPPORT_LAYOUTS, "antichain")

LISTED_STATES, LISTED_LIMIT = 1_000, 2_000
"""The antichain method lists its certified controller (for the product-chain checker, the
controller file and DOT) on models of at most LISTED_STATES states, when at most
LISTED_LIMIT supports are reachable under it; otherwise the certificate is the witness."""
