"""What the winning region tells a user: shields, and why the answer is NO.

* :func:`shield` lists, for every winning observation <Y, R> (or Y on a fast path) of the
  belief-observation product, the actions in Allow(<Y, R>, Z*): playing only those keeps the
  almost-sure guarantee (the permissive shield of Junges, Jansen and Seshia, CAV 2021), and,
  after each action and observation, the guesses R' that keep it.
* :func:`why_not` explains a NO: the initial belief is outside Z*, and a shortest
  action/observation sequence leads to a belief from which no continuation wins: one outside
  W_safe (every play risks a guessed-recurrent state reaching a bad one) or one lost in the
  first outer round of the fixpoint (some hidden state cannot reach the target at all).
"""

from __future__ import annotations

from collections import deque
from typing import Any

from almostsure.frontend.ir import ExplicitPomdp

from .controller import set_name
from .fixpoints import Region
from .product import IDENTITY, BeliefObservationPomdp


def _observation_name(g: ExplicitPomdp, gh: BeliefObservationPomdp, o: int) -> str:
    mask = gh.mask[o]
    z = gh.base.obs[(mask & -mask).bit_length() - 1]
    return g.observations[z] if z < len(g.observations) else gh.base.obs_names[z]


def _names(gh: BeliefObservationPomdp, mask: int) -> list[str]:
    return [gh.base.names[q] for q in range(mask.bit_length()) if mask >> q & 1]


def shield(g: ExplicitPomdp, gh: BeliefObservationPomdp, region: Region) -> dict[str, Any]:
    """The shield as a JSON object (format ``almostsure-shield/1``), in product order."""
    entries = []
    for o, key in enumerate(gh.keys):
        if key.kind not in ("act", "support") or not region.inside[o]:
            continue
        entry: dict[str, Any] = {"support": _names(gh, key.support)}
        if key.kind == "act":
            entry["guess"] = _names(gh, key.guess)
        allowed = region.allowed(gh, o)
        entry["actions"] = [g.actions[gh.move_rel[m]] for m in allowed]
        if key.kind == "act":
            entry["next_guesses"] = [
                {"action": g.actions[gh.move_rel[m]], "observation": _observation_name(g, gh, t),
                 "guesses": [_names(gh, gh.keys[gh.move_targets[c][0]].guess)
                             for c in region.allowed(gh, t)]}
                for m in allowed for t in gh.move_targets[m]]
        entries.append(entry)
    return {"format": "almostsure-shield/1", "model": g.name, "entries": entries}


def _root_cause(gh: BeliefObservationPomdp, region: Region, o: int) -> str | None:
    """Why observation o can never win, if it is a root cause (see the module docstring).

    An observation outside Z* that never left it in an outer round was never inside: it is
    outside W_safe.
    """
    if not gh.moves[o]:
        return "a state guessed recurrent can reach a bad state (inconsistent guess)"
    if not region.inside[o] and region.lost_in[o] == 0:
        return "every action risks a state guessed recurrent reaching a bad state"
    if region.lost_in[o] == 1:
        target = ("the priority-0 states" if gh.keys[o].kind == "support" else
                  "a set of states that can recur while winning")
        return f"some hidden state can never reach {target}, whatever the controller does"
    return None


def why_not(g: ExplicitPomdp, gh: BeliefObservationPomdp, region: Region) -> list[str]:
    """Lines explaining why the initial observation is outside Z* (breadth-first search)."""
    parent: dict[int, tuple[int, int]] = {gh.initial: (-1, -1)}
    queue = deque([gh.initial])
    found = None
    while queue:
        o = queue.popleft()
        if not region.inside[o] and _root_cause(gh, region, o):
            found = o
            break
        for m in gh.moves[o]:
            for t in gh.move_targets[m]:
                if t not in parent:
                    parent[t] = (o, m)
                    queue.append(t)
    initial = f"the initial belief {set_name(gh.base.names, gh.mask[gh.initial])} is losing"
    if found is None:
        return [initial]
    if found == gh.initial:
        return [f"{initial}: {_root_cause(gh, region, found)}"]
    steps = []
    o = found
    while parent[o][0] >= 0:
        prev, m = parent[o]
        if gh.move_rel[m] == IDENTITY:
            if gh.keys[o].kind == "act" and gh.keys[prev].kind != "init" and gh.keys[o].guess:
                steps.append(f"guess {set_name(gh.base.names, gh.keys[o].guess)}")
        else:
            steps.append(f"{g.actions[gh.move_rel[m]]} -> {_observation_name(g, gh, o)}")
        o = prev
    key = gh.keys[found]
    belief = set_name(gh.base.names, key.support)
    if key.kind == "act":
        belief += f" with guess {set_name(gh.base.names, key.guess)}"
    sequence = ", ".join(reversed(steps))
    return [initial, f"after {sequence}: belief {belief}: {_root_cause(gh, region, found)}"]
