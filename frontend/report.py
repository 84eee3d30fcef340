"""The words of the text report: sizes of the user's model, the objective as the user wrote
it, and the explanation of a NO.

* :func:`objective_words` gives the objective of a run as written: the path formula of a
  property (``F "goal"`` for ``Pmax=? [ F "goal" ]``), an LTL formula, an automaton file, a
  ``--parity`` expression or a Cassandra target, from the loaders' ``describe`` lines.
* :func:`verdict_reason` says what the verdict means for that objective, and
  :func:`method_line` which pipeline decided it (ALGORITHM.md's words stay on that line).
* :func:`sizes_line` reports the model's own counts first (as Storm builds it: no losing
  sink), then the POMDP that was solved (with the sink, or the product with an automaton),
  the reduction and the belief product.
* :func:`explanation_lines` writes the explanation of a NO (``explicit/explain.py``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

METHODS = {
    "trivial": "trivial case",
    "reach": "reachability fast path (ALGORITHM.md 8.2)",
    "buchi": "Buchi fast path (ALGORITHM.md 8.4)",
    "general": "reduction to coBuchi and belief-observation product (ALGORITHM.md 3-7)",
}


def objective_words(describe: Sequence[tuple[str, str]]) -> str:
    """The objective as the user wrote it, from the loader's ``describe`` lines: the path
    formula inside the brackets of a property (``property``, or ``objective`` with its
    classification tag dropped), the formula of ``--ltl``, ``the automaton FILE``, ``the
    parity objective of the priorities EXPR``; for a file that carries its priorities (PPS),
    ``the parity objective of the file``."""
    lines = dict(describe)
    text = lines.get("property")
    if text is None:
        text = lines.get("objective")
        if text is None:
            return "the parity objective of the file"
        if text.endswith("]") and " [" in text:
            text = text[:text.rindex(" [")]              # the classification tag
    if "[" in text and text.endswith("]"):                # Pmax=? [ F "goal" ]
        return " ".join(text[text.index("[") + 1:-1].split())
    for prefix, replacement in (("LTL ", ""), ("automaton ", "the automaton "),
                                ("parity ", "the parity objective of the priorities ")):
        if text.startswith(prefix):
            return replacement + text[len(prefix):]
    return text


def verdict_reason(verdict: bool, objective: str) -> str:
    """What the verdict says of the objective."""
    if verdict:
        return f"a finite-memory controller satisfies {objective} with probability 1"
    return f"no finite-memory controller satisfies {objective} with probability 1"


def method_line(method: str, reason: str) -> str:
    """The pipeline that decided, with the solver's own reason on the trivial case."""
    return f"{METHODS[method]}: {reason}" if method == "trivial" else METHODS[method]


def sizes_line(info: Mapping[str, Any], stats: Mapping[str, Any]) -> str:
    """The model's states, choices and observations, then the POMDP solved (when it differs:
    the losing sink, the product with an automaton), the reduction and the product."""
    parts = [f"{info['states']} states"]
    parts += [f"{info[key]} {key}" for key in ("choices", "observations") if key in info]
    solved = stats["states"]
    if "automaton_states" in info:
        parts.append(f"{solved} in the product with the automaton"
                     + (" (with the losing sink)" if info.get("sink") else ""))
    elif solved != info["states"]:
        parts.append(f"{solved} with the losing sink")
    if "antichain" in stats:
        work = stats["antichain"]
        parts.append(f"supports not listed: {work['antichain_elements']} maximal winning "
                     f"supports, {work['blocks']} blocks, {work['outer_rounds']} outer rounds")
        return ", ".join(parts)
    parts += [f"{stats['reduced_states']} after the reduction",
              f"{stats['supports']} belief supports (largest {stats['max_support']})",
              f"{stats['product_states']} product states"]
    return ", ".join(parts)


def explanation_lines(explanation: Mapping[str, Any] | None) -> list[str]:
    """The ``why not:`` lines of a NO: the explanation's own lines (none on YES)."""
    return [] if explanation is None else list(explanation["text"])
