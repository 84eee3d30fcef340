"""Explicit construction of PRISM-language models: a :class:`Program` to an :class:`ExplicitModel`.

The semantics are PRISM's (prism/src/parser, prism/src/simulator/Updater.java), checked against
Storm where Storm builds the same files:

* Constants come from the file or from ``constants`` (the command-line ``--const N=4``, see
  :func:`frontend.constants.parse_constants`); each is typed (int, double, bool; untyped means int) and may depend
  on other constants.  Formulas are macros, labels and observables Boolean (labels) or int or
  Boolean (observables) expressions; every expression is type-checked with PRISM's rules
  (``/`` is always double division, ``floor``, ``ceil`` and ``mod`` return ints, ``mod`` of a
  negative number is non-negative, ``pow`` of two ints is an int).
* Variables are the globals, then each module's locals, in file order.  Module renaming
  substitutes variables, actions, constants and functions.  As in PRISM, formulas are expanded
  before renaming (a renamed module renames inside the formulas it uses).  Renaming a formula
  ``f=g``, which PRISM refuses, follows Storm: the renamed module uses ``g`` where the base
  module uses ``f`` (and renames inside ``g`` too).
* The state space is everything reachable from the single initial state.  In a state, every
  enabled unlabelled command is one choice; for an action ``a``, every combination of one
  enabled ``a``-command from each module with ``a`` in its alphabet is one choice (none if some
  such module has no enabled ``a``-command), with multiplied probabilities and combined updates.
  Each command's probabilities must be finite, non-negative and sum to 1 (within 1e-6), and
  updates must keep variables in range.  Branches to one successor are merged, zero branches
  dropped.  A DTMC state with several enabled choices takes each with equal probability
  (PRISM's and Storm's rule).  Labelled commands may write global variables (Storm; PRISM
  refuses it), but two modules synchronising on an action cannot both write one.
* Actions are named by label: ``[]`` for unlabelled commands, and ``a``, ``a#2``, ``a#3`` for the
  first, second and third choice labelled ``a`` in a state (in the order module, command of the
  file).  A state with no choice gets a self-loop under the action ``[deadlock]`` (PRISM's and
  Storm's default; an error with ``fix_deadlocks=False``).  A DTMC has the one action ``[]``.
* The observation of a POMDP state is the valuation of the observables (the variables of the
  ``observables`` blocks and the ``observable "n" = e;`` expressions, in file order).  States
  with one observation must enable the same actions (PRISM's rule; Storm does not check), unless
  ``disabled_to_sink`` keeps such models (the missing actions stay ``()``).  MDP and DTMC
  states are observed fully; a POMDP must declare observables and the other types must not.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import PurePath
from typing import Any, Callable, Mapping

from almostsure.frontend.ir import ExplicitModel
from almostsure.frontend.limits import check_states
from almostsure.frontend.prism_ast import Program
from almostsure.frontend.prism_semantics import (DEADLOCK, PROBABILITY_TOLERANCE, RUNTIME, UNLABELLED, Cmd,
                                      Code, EvalError, Semantics, Var, deadlock_warning,
                                      observation_text, probabilities_ok, show_value)



@dataclass(frozen=True)
class BuildResult:
    """The built model, the warnings of the build (in order) and a few statistics.

    ``stats`` has ``states``, ``choices``, ``transitions`` (successor entries, as Storm counts
    them), ``observations``, ``actions``, ``deadlocks`` and ``build_seconds``; ``constants``
    the value of every constant of the model (for properties that mention them).
    """

    model: ExplicitModel
    warnings: tuple[str, ...]
    stats: dict
    constants: Mapping[str, int | float | bool] = field(default_factory=dict)


# ---- code generation --------------------------------------------------------------------------


def _generate_expand(build: Semantics, n: int) -> str:
    """Python source of ``_expand(s) -> [(label, commands, [(p, successor), ...]), ...]``.

    ``label`` is 0 for unlabelled choices and 1 + the index in ``build.labels_order`` for an
    action; ``commands`` are the ids of the commands of the choice.
    """
    lines = ["def _expand(s):", f"    {_unpack(n)} = s", "    out = []"]
    for cmd in build.commands:
        if cmd.action is None:
            _emit_command(lines, "    ", cmd, list(range(n)), True,
                          lambda br: f"out.append((0, ({cmd.id},), {br}))")
    for li, action in enumerate(build.labels_order, start=1):
        participants = [mi for mi, m in enumerate(build.modules) if action in m.actions]
        written = {mi: sorted({i for c in build.commands if c.module == mi and c.action == action
                               for _, assigned in c.branches for i in assigned})
                   for mi in participants}
        indent = "    "
        for depth, mi in enumerate(participants):
            lines.append(f"{indent}c{depth} = []")
            for cmd in build.commands:
                if cmd.module == mi and cmd.action == action:
                    _emit_command(lines, indent, cmd, written[mi], False,
                                  lambda br, d=depth, c=cmd: f"c{d}.append(({c.id}, {br}))")
            lines.append(f"{indent}if c{depth}:")
            indent += "    "
        owner = {i: depth for depth, mi in enumerate(participants) for i in written[mi]}
        loops = " ".join(
            f"for p{d}, {''.join(f'w{d}_{i}, ' for i in written[mi])}in b{d}"
            for d, mi in enumerate(participants))
        prob = " * ".join(f"p{d}" for d in range(len(participants)))
        succ = ", ".join(f"w{owner[i]}_{i}" if i in owner else f"v{i}" for i in range(n))
        for d in range(len(participants)):
            lines.append(f"{indent}for k{d}, b{d} in c{d}:")
            indent += "    "
        ids = "".join(f"k{d}, " for d in range(len(participants)))
        lines.append(f"{indent}out.append(({li}, ({ids}), [({prob}, ({succ},)) {loops}]))")
    lines.append("    return out")
    return "\n".join(lines)


def _unpack(n: int) -> str:
    """``v0, v1, ..., `` for unpacking a state of ``n`` variables."""
    return "".join(f"v{i}, " for i in range(n))


def _emit_command(lines: list[str], indent: str, cmd: Cmd, written: list[int], full: bool,
                  emit: Callable[[str], str]) -> None:
    """Append the code of one command: if the guard holds, compute its branch list and pass it
    to ``emit``.  The list holds ``(p, successor)`` if ``full`` (``written`` is then every
    variable), else ``(p, value of each variable in written...)``."""
    if cmd.guard.const and not cmd.guard.value:
        return
    body = indent
    if not cmd.guard.const:
        lines.append(f"{indent}if {cmd.guard.src}:")
        body = indent + "    "
    probs = [p for p, _ in cmd.branches]
    if all(p.const for p in probs):
        values = [p.value for p in probs]
        if not probabilities_ok(values):
            lines.append(f"{body}_bad_probabilities({cmd.id}, s, None)")
            return
        prob_src = [repr(float(v)) for v in values]
        keep = [j for j, v in enumerate(values) if v != 0]
    else:
        prob_src = [f"q{j}" for j in range(len(probs))]
        for j, p in enumerate(probs):
            lines.append(f"{body}q{j} = {p.src}")
        cond = " and ".join(f"q{j} >= 0.0" for j in range(len(probs)))
        total = " + ".join(prob_src)
        lines.append(f"{body}if not ({cond} and -{PROBABILITY_TOLERANCE!r} <= {total} - 1.0 <= "
                     f"{PROBABILITY_TOLERANCE!r}):")
        lines.append(f"{body}    _bad_probabilities({cmd.id}, s, [{', '.join(prob_src)}])")
        keep = list(range(len(probs)))
    entries = []
    for j in keep:
        assigned = cmd.branches[j][1]
        vals = [assigned[i].src if i in assigned else f"v{i}" for i in written]
        if full:
            entries.append(f"({prob_src[j]}, ({''.join(v + ', ' for v in vals)}))")
        else:
            entries.append(f"({prob_src[j]}, {''.join(v + ', ' for v in vals)})")
    lines.append(f"{body}{emit('[' + ', '.join(entries) + ']')}")


def _generate_tuple_function(name: str, codes: list[str], n: int) -> str:
    """Python source of ``name(s) -> (code0, code1, ...)``."""
    body = "".join(f"{c}, " for c in codes)
    return f"def {name}(s):\n    {_unpack(n)} = s\n    return ({body})"


def _generate_range_check(variables: list[Var], n: int) -> str:
    """Python source of ``_in_range(t)``: whether every int variable of state ``t`` is in range."""
    tests = [f"{v.low} <= t[{v.index}] <= {v.high}" for v in variables if v.type == "int"]
    return f"def _in_range(t):\n    return {' and '.join(tests) or 'True'}"


# ---- exploration ------------------------------------------------------------------------------


def build_explicit(program: Program, constants: Mapping[str, str] = {}, *,  # noqa: B006
                   fix_deadlocks: bool = True, disabled_to_sink: bool = False,
                   max_states: int | None = None) -> BuildResult:
    """Build the reachable state space of ``program`` (see the module docstring); more than
    ``max_states`` states stop the search with :class:`frontend.limits.StateLimitReached`."""
    start = time.perf_counter()
    build = Semantics(program, constants, fix_deadlocks, disabled_to_sink)
    try:
        return _build(build, start, max_states)
    except RecursionError:
        raise build.error("the model's expressions are nested too deeply for the explicit "
                          "builder", None) from None


def _build(build: Semantics, start: float, max_states: int | None) -> BuildResult:
    """The body of :func:`build_explicit`."""
    labels, observables = build.resolve()
    variables = build.ordered_variables()
    n = len(variables)
    namespace = dict(RUNTIME)
    namespace["_bad_probabilities"] = lambda cid, s, values: _bad_probabilities(
        build, cid, s, values, variables)
    source = "\n\n".join([
        _generate_expand(build, n),
        _generate_tuple_function("_observe", [code.src for _, code in observables], n),
        _generate_tuple_function("_labels", [code.src for _, code in labels], n),
        _generate_range_check(variables, n)])
    try:
        exec(compile(source, f"<prism model {build.file}>", "exec"), namespace)
    except (SyntaxError, RecursionError, MemoryError):
        raise build.error("the model's expressions are nested too deeply for the explicit "
                          "builder", None) from None
    explored = _explore(build, variables, namespace, max_states)
    model, stats = _assemble(build, variables, labels, observables, namespace, explored)
    stats["build_seconds"] = time.perf_counter() - start
    constants = {name: code.value for name, code in build.constant_values.items()}
    return BuildResult(model, tuple(build.warnings), stats, constants)


def _bad_probabilities(build: Semantics, cid: int, s: tuple, values: list[float] | None,
                       variables: list[Var]) -> None:
    """Raise the InputError for command ``cid``'s probabilities in state ``s`` (``values``
    None: the constant probabilities of the command)."""
    cmd = build.commands[cid]
    if values is None:
        values = [p.value for p, _ in cmd.branches]
    raise build.bad_probabilities(cmd, s, values)


@dataclass
class _Explored:
    """The result of the breadth-first search."""

    states: list[tuple]
    rows: list[list[tuple[tuple[int, int], tuple[tuple[int, float], ...]]]]
    deadlocks: list[int]


def _explore(build: Semantics, variables: list[Var], namespace: dict,
             max_states: int | None) -> _Explored:
    """Breadth-first search from the initial state (at most ``max_states`` states)."""
    expand = namespace["_expand"]
    in_range = namespace["_in_range"]
    dtmc = build.program.model_type == "dtmc"
    initial = tuple(v.init for v in variables)
    index = {initial: 0}
    states = [initial]
    rows: list[list] = []
    deadlocks: list[int] = []
    deadlock_key = (len(build.labels_order) + 1, 1)
    i = 0
    while i < len(states):
        s = states[i]
        choices = _evaluate(build, variables, expand, s)
        if dtmc and choices:
            weight = 1.0 / len(choices)
            merged = [(p * weight, t) for _, _, branches in choices for p, t in branches]
            choices = [(0, tuple(c for _, cmds, _ in choices for c in cmds), merged)]
        row = []
        seen: dict[int, int] = {}
        for label, cmds, branches in choices:
            dist: dict[int, float] = {}
            for p, t in branches:
                if p == 0:
                    continue
                j = index.get(t)
                if j is None:
                    if not in_range(t):
                        _range_error(build, variables, s, t, cmds)
                    j = index[t] = len(states)
                    states.append(t)
                    check_states(len(states), max_states, "the model's reachable states",
                                 f"{len(states)} found, {i} expanded")
                dist[j] = dist.get(j, 0.0) + p
            k = seen[label] = seen.get(label, 0) + 1
            row.append(((label, k), tuple(sorted(dist.items()))))
        if not row:
            if not build.fix_deadlocks:
                raise build.deadlock_error(s)
            deadlocks.append(i)
            row.append(((0, 1) if dtmc else deadlock_key, ((i, 1.0),)))
        rows.append(row)
        i += 1
    return _Explored(states, rows, deadlocks)


def _evaluate(build: Semantics, variables: list[Var], function: Callable[[tuple], Any],
              s: tuple) -> Any:
    """``function(s)`` for a generated function, with evaluation errors as InputErrors."""
    try:
        return function(s)
    except EvalError as err:
        raise build.evaluation_error(err, s) from None
    except (OverflowError, ValueError, ZeroDivisionError) as err:
        raise build.arithmetic_error(err, s) from None


def _range_error(build: Semantics, variables: list[Var], s: tuple, t: tuple,
                 cmds: tuple[int, ...]) -> None:
    """Raise the InputError for successor ``t`` of ``s`` that leaves a variable's range."""
    var = next(v for v in variables if v.type == "int" and not v.low <= t[v.index] <= v.high)
    cmd = next((build.commands[c] for c in cmds
                if any(var.index in assigned for _, assigned in build.commands[c].branches)),
               build.commands[cmds[0]])
    raise build.out_of_range(var, t[var.index], s, cmd)


def _assemble(build: Semantics, variables: list[Var], labels: list[tuple[str, Code]],
              observables: list[tuple[str, Code]], namespace: dict,
              explored: _Explored) -> tuple[ExplicitModel, dict]:
    """The ExplicitModel and the statistics of an explored state space."""
    program = build.program
    states, rows = explored.states, explored.rows
    dtmc = program.model_type == "dtmc"
    names = ["[]"] + build.labels_order + [DEADLOCK]
    keys = sorted({key for row in rows for key, _ in row})
    actions = tuple(UNLABELLED if dtmc else
                    names[label] if k == 1 else f"{names[label]}#{k}" for label, k in keys)
    column = {key: a for a, key in enumerate(keys)}
    empty: tuple = ()
    transitions = []
    choices = successors = 0
    for row in rows:
        cells = [empty] * len(keys)
        for key, dist in row:
            cells[column[key]] = dist
            successors += len(dist)
        choices += len(row)
        transitions.append(tuple(cells))
    state_names = _names_of(variables, states)
    values: list[tuple] = []
    if program.model_type == "pomdp":
        observation, observation_names, values = _observations(build, variables, observables,
                                                               namespace, states)
        if not build.disabled_to_sink:
            _check_observations(build, actions, transitions, observation, observation_names,
                                state_names)
    else:
        observation, observation_names = tuple(range(len(states))), state_names
    label_sets = _label_sets(build, variables, labels, namespace, states, explored.deadlocks)
    for j, (name, code) in enumerate(observables):
        if code.type == "bool":
            holds = {z for z, value in enumerate(values) if value[j]}
            label_sets[name] = frozenset(s for s, z in enumerate(observation) if z in holds)
    for name, held in (("init", frozenset({0})), ("deadlock", frozenset(explored.deadlocks))):
        label_sets.setdefault(name, held)
    if explored.deadlocks:
        build.warnings.append(deadlock_warning(len(explored.deadlocks)))
    model = ExplicitModel(
        name=PurePath(build.file).stem or build.file, states=state_names, actions=actions,
        observations=observation_names, observation=observation, initial=0,
        transitions=tuple(transitions), labels=label_sets,
        variables=tuple(v.name for v in variables), valuations=tuple(states))
    stats = {"states": len(states), "choices": choices, "transitions": successors,
             "observations": len(observation_names), "actions": len(actions),
             "deadlocks": len(explored.deadlocks)}
    return model, stats


class _Texts(dict):
    """``name=value`` strings of one variable, made on first use."""

    def __init__(self, name: str) -> None:
        super().__init__()
        self.name = name

    def __missing__(self, value: Any) -> str:
        text = self[value] = f"{self.name}={show_value(value)}"
        return text


def _names_of(variables: list[Var], states: list[tuple]) -> tuple[str, ...]:
    """The valuation strings of all states."""
    texts = [_Texts(v.name) for v in variables]
    pairs = list(enumerate(texts))
    return tuple(", ".join([t[s[i]] for i, t in pairs]) for s in states)


def _observations(build: Semantics, variables: list[Var], observables: list[tuple[str, Code]],
                  namespace: dict, states: list[tuple]
                  ) -> tuple[tuple[int, ...], tuple[str, ...], list[tuple]]:
    """The observation of every state, the observation names (in first-seen order) and the
    values of the observables in each observation."""
    observe = namespace["_observe"]
    index: dict[tuple, int] = {}
    observation = []
    for s in states:
        value = _evaluate(build, variables, observe, s)
        observation.append(index.setdefault(value, len(index)))
    obs_names = [name for name, _ in observables]
    texts = tuple(observation_text(obs_names, value) for value in index)
    return tuple(observation), texts, list(index)


def _check_observations(build: Semantics, actions: tuple[str, ...], transitions: list[tuple],
                        observation: tuple[int, ...], observation_names: tuple[str, ...],
                        state_names: tuple[str, ...]) -> None:
    """States with one observation must enable the same actions."""
    first: dict[int, tuple[int, frozenset[int]]] = {}
    for s, row in enumerate(transitions):
        enabled = frozenset(a for a, dist in enumerate(row) if dist)
        z = observation[s]
        if z not in first:
            first[z] = (s, enabled)
            continue
        other, other_enabled = first[z]
        if enabled != other_enabled:
            raise build.observation_conflict(
                (state_names[other], state_names[s]), observation_names[z],
                tuple(tuple(actions[a] for a in sorted(acts))
                      for acts in (other_enabled, enabled)))


def _label_sets(build: Semantics, variables: list[Var], labels: list[tuple[str, Code]],
                namespace: dict, states: list[tuple],
                deadlocks: list[int]) -> dict[str, frozenset[int]]:
    """The states where each label holds."""
    evaluate = namespace["_labels"]
    names = [name for name, _ in labels]
    holds: list[list[int]] = [[] for _ in names]
    for s, state in enumerate(states):
        for j, value in enumerate(_evaluate(build, variables, evaluate, state)):
            if value:
                holds[j].append(s)
    return {name: frozenset(h) for name, h in zip(names, holds)}
