r"""A PRISM program straight onto BDDs: ``encode_prism(program) -> SymbolicModel``, with no
explicit state enumeration (the way the symbolic engines of PRISM and Storm build models).

The semantics, the action names and the error messages are those of the explicit builder
(``explicit/prism_build.py``; both take constants, renaming, formulas, types and messages
from ``frontend/prism_semantics.py``):

* Each variable x with range [l..h] is the group ``v_x`` of width(h - l + 1) bits holding
  x - l (a Boolean: one bit), each bit followed by its primed copy, the groups declared in
  program order (PRISM's default order) below the action group ``a``.
* A command c = [act] g -> p_1 : u_1 + ... + p_n : u_n of module M is the relation

      R_c(s, s') = [[g]] /\ \/_j ([[p_j != 0]] /\ /\_{x := e in u_j} \/_v ([[e = v]] /\ x' = v)
                                              /\ /\_{x in W \ u_j} x' = x)

  over the values v of e inside x's range, W the variables it may write (all variables for
  an unlabelled command, those M writes in action act otherwise).  An unlabelled command is
  one choice; a choice of action act is one command c_M of each module M with act in its
  alphabet, synchronised by conjunction:  T(s, s') = /\_M R_{c_M} /\ /\_{x not written} x' = x.
* The k-th enabled choice of a label in a state is the action "label#k" (``[]``, ``a``,
  ``a#2``, ... and ``[deadlock]`` for the self-loop of a state without choice): the states
  where a choice is the k-th are those where exactly k - 1 earlier choices are enabled.
* Reach = mu X. Init \/ Image(X), breadth first; before each layer is expanded its states
  are checked in the explicit builder's order: evaluation errors (masked where Python's
  short-circuit evaluation does not reach), probabilities (their sum as a partition), then
  updates leaving a variable's range, then deadlocks (with ``fix_deadlocks=False``).  An
  error names a state of the first layer where it happens.
* Observations are the reachable classes of equal observable values, computed by splitting
  Reach by each observable's value partition, named "o=1, g=false", ordered by the layer in
  which they first occur (then by the observables' values in the order of their partition).
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from itertools import product
from pathlib import PurePath

from almostsure.frontend.state_expressions import FORMULA_EXPECTED, check_expression
from almostsure.frontend.errors import InputError
from almostsure.frontend.limits import LimitReached
from almostsure.frontend.prism_ast import Assignment as Update, Command, Expr, Pos, Program
from almostsure.frontend.prism_semantics import (DEADLOCK, PROBABILITY_TOLERANCE, UNLABELLED, Cmd,
                                      EvalError, Semantics, Var, deadlock_warning,
                                      observation_text, probabilities_ok, toward_zero)

from . import bits, ops
from .backend import Bdd, live_nodes, new_bdd, pick, without_frames
from .compile import StateCode
from .encoding import Encoding
from .expressions import (MAX_VALUES, BeyondSymbolic, Evaluator, Value, constant, masked,
                          refile)
from .ops import reachable
from .model import SymbolicModel

Assignment = dict[str, bool]
"""A full assignment of the state bits (one state)."""


class NodeLimitReached(LimitReached):
    """The BDD manager grew beyond ``max_nodes`` while encoding a program."""


@dataclass(frozen=True)
class _Check:
    """States where building fails, and the error for one of them."""

    states: Bdd
    error: Callable[[Assignment], InputError]


@dataclass(frozen=True)
class _Command:
    """A command on BDDs: guard, relation R_c, and its checks (unmasked by the context)."""

    cmd: Cmd
    guard: Bdd
    relation: Bdd
    checks: tuple[_Check, ...]
    range_checks: tuple[_Check, ...]


@dataclass(frozen=True)
class _Choice:
    """One unlabelled command or one combination of synchronising commands."""

    label: int
    enabled: Bdd
    relation: Bdd


def encode_prism(program: Program, constants: Mapping[str, str] = {},  # noqa: B006
                 *, file: str = "<--prop>", fix_deadlocks: bool = True,
                 disabled_to_sink: bool = False, backend: str | None = None,
                 reordering: bool = False, max_nodes: int | None = None,
                 max_values: int = MAX_VALUES) -> SymbolicModel:
    """The reachable part of ``program`` on BDDs (see the module docstring).

    ``constants``, ``fix_deadlocks`` and ``disabled_to_sink`` are those of
    :func:`explicit.prism_build.build_explicit` (``--const``, ``--no-fix-deadlocks``,
    ``--disabled-to-sink``); its warnings are the model's ``warnings``.
    ``file`` is the source that errors of the model's ``evaluate`` cite (a property).
    ``max_nodes`` stops the build (:class:`NodeLimitReached`) when the manager holds more
    nodes; ``max_values`` bounds the distinct values of one expression.
    """
    sem = Semantics(program, constants, fix_deadlocks, disabled_to_sink)
    try:
        return _Encoder(sem, backend, reordering, max_nodes, max_values).model(file)
    except RecursionError as err:
        without_frames(err)
        error = sem.error("the model's expressions are nested too deeply for the symbolic "
                          "builder", None)
        raise BeyondSymbolic(error.message, error.file, error.line, error.column) from None
    except (InputError, LimitReached) as err:
        # Drop the frames that hold BDDs: a caller keeping the error (and its traceback)
        # would otherwise keep nodes alive until after their manager is gone.
        raise without_frames(err) from None


class _Encoder:
    """One run of :func:`encode_prism`."""

    def __init__(self, sem: Semantics, backend: str | None, reordering: bool,
                 max_nodes: int | None, max_values: int) -> None:
        self.sem = sem
        self.labels, self.observables = sem.resolve()
        self.variables = sem.ordered_variables()
        self.max_nodes = max_nodes
        self.enc = Encoding(new_bdd(backend, reordering))
        self.enc.declare([("a", bits.width_of(self.max_actions()), False)])
        for v in self.variables:
            self.enc.declare([(_group(v), bits.width_of(v.high - v.low + 1), True)])
        self.bdd = self.enc.bdd
        self.state = tuple(_group(v) for v in self.variables)
        self.state_vars = self.enc.vars(self.state)
        self.evaluator = Evaluator(sem, self.bdd, partial(_leaf, self.enc), None, max_values)
        self.layers: list[Bdd] = []

    # ---- variables and states

    def max_actions(self) -> int:
        """An upper bound on the number of actions, known before any BDD is built: the
        unlabelled commands, the combinations of each action's commands, and [deadlock]."""
        sem = self.sem
        if sem.program.model_type == "dtmc":
            return 1
        live = [c for c in sem.commands if not (c.guard.const and not c.guard.value)]
        count = 1 + sum(1 for c in live if c.action is None)
        for action in sem.labels_order:
            combos = 1
            for mi, m in enumerate(sem.modules):
                if action in m.actions:
                    combos *= sum(1 for c in live if c.module == mi and c.action == action)
            count += combos
        return count

    def values_of(self, assignment: Assignment) -> tuple:
        """The variables' values in a state."""
        return _values_of(self.enc, self.variables, assignment)

    def first(self, u: Bdd) -> Assignment:
        """A state of ``u`` in the earliest breadth-first layer that meets it."""
        for layer in self.layers:
            if layer & u != self.bdd.false:
                u &= layer
                break
        found = pick(u, self.state_vars)
        assert found is not None, "first() of an empty set"
        return found

    def check_nodes(self, doing: str) -> None:
        """Stop when the manager holds more than ``max_nodes`` nodes."""
        if self.max_nodes is not None and live_nodes(self.bdd) > self.max_nodes:
            raise NodeLimitReached(f"limit of {self.max_nodes} BDD nodes reached "
                                   f"({live_nodes(self.bdd)} live) while {doing}")

    # ---- errors

    def evaluation_checks(self, value: Value, mask: Bdd) -> list[_Check]:
        """The evaluation errors of ``value`` in the states of ``mask``."""
        return [_Check(u, lambda s, err=err: self.evaluation_error(err, s))
                for err, u in masked(value.errors, mask).values()]

    def evaluation_error(self, err: Exception, s: Assignment) -> InputError:
        return _evaluation_error(self.sem, err, self.values_of(s))

    def raise_first(self, checks: list[_Check], within: Bdd) -> None:
        """Raise the error of the first check that holds in a state of ``within``."""
        for check in checks:
            hit = check.states & within
            if hit != self.bdd.false:
                raise check.error(self.first(hit))

    # ---- commands

    def command(self, cmd: Cmd, ast: Command, written: list[int]) -> _Command:
        r"""R_c(s, s') = [[g]] /\ \/_j ([[p_j != 0]] /\ U_j) and the checks of the command."""
        false = self.bdd.false
        guard = self.evaluator.value(ast.guard)
        checks = self.evaluation_checks(guard, self.bdd.true)
        g = guard.holds(self.bdd)
        codes = [p for p, _ in cmd.branches]
        if all(p.const for p in codes):
            values = [p.value for p in codes]
            if not probabilities_ok(values):
                checks.append(_Check(g, lambda s: self.sem.bad_probabilities(
                    cmd, self.values_of(s), values)))
                return _Command(cmd, g, false, tuple(checks), ())
            nonzero = {j: self.bdd.true for j, v in enumerate(values) if v != 0}
            ok = self.bdd.true
        else:
            probabilities = [self.probability(b.probability) for b in ast.branches]
            for p in probabilities:
                checks += self.evaluation_checks(p, g)
            ok = self.probabilities_ok(probabilities, ast.pos)
            checks.append(_Check(g & ~ok, lambda s: self.sem.bad_probabilities(
                cmd, self.values_of(s), [p.value_at(s) for p in probabilities])))
            nonzero = {j: p.where(lambda v: v != 0, self.bdd)
                       for j, p in enumerate(probabilities)}
        relation, range_checks = false, []
        for j, where in nonzero.items():
            update, branch_checks, out = self.update(cmd, ast.branches[j].assignments, written,
                                                     g & ok, g & ok & where)
            checks += branch_checks
            range_checks += out
            relation |= where & update
        return _Command(cmd, g, g & relation, tuple(checks), tuple(range_checks))

    def probability(self, e: Expr | None) -> Value:
        """A branch's probability (1 when omitted)."""
        return constant(1.0, "double", self.bdd) if e is None else self.evaluator.value(e)

    def probabilities_ok(self, probabilities: list[Value], at: Pos) -> Bdd:
        r"""/\_j [[p_j >= 0]] /\ [[|p_1 + ... + p_n - 1| <= tolerance]] (the sum as a partition,
        added left to right as the explicit builder adds)."""
        ok = self.bdd.true
        for p in probabilities:
            ok &= p.where(lambda v: v >= 0.0, self.bdd)
        total = probabilities[0]
        for p in probabilities[1:]:
            total = self.evaluator.apply(operator.add, [total, p], "double", at)
        return ok & total.where(
            lambda v: -PROBABILITY_TOLERANCE <= v - 1.0 <= PROBABILITY_TOLERANCE, self.bdd)

    def update(self, cmd: Cmd, assignments: tuple[Update, ...], written: list[int], evaluated: Bdd,
               taken: Bdd) -> tuple[Bdd, list[_Check], list[_Check]]:
        r"""U_j = /\_{x := e} \/_v ([[e = v]] /\ x' = v) /\ /\_{x in W \ u_j} x' = x, with
        the evaluation checks (in ``evaluated``) and range checks (in ``taken``)."""
        by_index = {self.sem.variables[a.variable].index: a for a in assignments}
        u, checks, out = self.bdd.true, [], []
        for i in written:
            var = self.variables[i]
            if i not in by_index:
                u &= self.enc.same(_group(var))
                continue
            value = self.evaluator.value(by_index[i].expr)
            if by_index[i] in self.sem.truncated:  # Storm's int update that divides
                at = by_index[i].expr.pos
                value = self.evaluator.apply(
                    lambda x, at=(at.line, at.column): toward_zero(x, at), [value], "int", at)
            checks += self.evaluation_checks(value, evaluated)
            u &= self.assign(var, value)
            if var.type == "int":
                bad = value.where(lambda v, var=var: not var.low <= v <= var.high, self.bdd)
                out.append(_Check(taken & bad, lambda s, var=var, value=value: (
                    self.sem.out_of_range(var, value.value_at(s), self.values_of(s), cmd))))
        return u, checks, out

    def assign(self, var: Var, value: Value) -> Bdd:
        r"""\/_v ([[e = v]] /\ x' = v) over the values v in x's range."""
        u = self.bdd.false
        for v, part in value.parts.items():
            if var.type == "bool" or var.low <= v <= var.high:
                u |= part & self.enc.eq(_group(var), int(v) - (var.low if var.type == "int"
                                                                else 0), primed=True)
        return u

    def frame(self, indices: set[int]) -> Bdd:
        r"""/\_{x in indices} x' = x."""
        u = self.bdd.true
        for i in sorted(indices):
            u &= self.enc.same(_group(self.variables[i]))
        return u

    # ---- choices

    def choices(self) -> tuple[list[_Choice], list[_Check], list[_Check]]:
        """The choices in the explicit builder's order (unlabelled commands, then each action's
        combinations, nested by module), with the checks in the order it meets them."""
        sem = self.sem
        asts = [c for m in sem.modules for c in m.commands]
        every = list(range(len(self.variables)))
        live = [(cmd, ast) for cmd, ast in zip(sem.commands, asts)
                if not (cmd.guard.const and not cmd.guard.value)]
        choices, checks, range_checks = [], [], []
        for cmd, ast in live:
            if cmd.action is None:
                c = self.command(cmd, ast, every)
                self.check_nodes(f"encoding the command at line {cmd.pos.line}")
                choices.append(_Choice(0, c.guard, c.relation))
                checks += c.checks
                range_checks += c.range_checks
        for label, action in enumerate(sem.labels_order, start=1):
            modules = [mi for mi, m in enumerate(sem.modules) if action in m.actions]
            written = {mi: sorted({i for c in sem.commands if c.module == mi and
                                   c.action == action for _, assigned in c.branches
                                   for i in assigned}) for mi in modules}
            commands = [[self.command(cmd, ast, written[mi]) for cmd, ast in live
                         if cmd.module == mi and cmd.action == action] for mi in modules]
            self.check_nodes(f"encoding action {action}")
            some = [_any(self.bdd, cs) for cs in commands]
            for d, cs in enumerate(commands):
                before = _all(self.bdd, some[:d])
                others = before & _all(self.bdd, some[d + 1:])
                for c in cs:
                    checks += [_Check(k.states & before, k.error) for k in c.checks]
                    range_checks += [_Check(k.states & others, k.error) for k in c.range_checks]
            frame = self.frame(set(every) - {i for mi in modules for i in written[mi]})
            for combination in product(*commands):
                enabled, relation = self.bdd.true, frame
                for c in combination:
                    enabled &= c.guard
                    relation &= c.relation
                choices.append(_Choice(label, enabled, relation))
        return choices, checks, range_checks

    def keyed(self, choices: list[_Choice]) -> dict[tuple[int, int], Bdd]:
        r"""T_(label, k)(s, s') = \/ {choice relation /\ "k - 1 earlier choices of the label
        are enabled"} (all choices under (0, 1) in a DTMC)."""
        if self.sem.program.model_type == "dtmc":
            relation = self.bdd.false
            for choice in choices:
                relation |= choice.relation
            return {(0, 1): relation}
        relations: dict[tuple[int, int], Bdd] = {}
        counts: dict[int, list[Bdd]] = {}
        for choice in choices:
            before = counts.setdefault(choice.label, [self.bdd.true])
            after = [self.bdd.false] * (len(before) + 1)
            for c, u in enumerate(before):
                here = u & choice.enabled
                if here != self.bdd.false:
                    key = (choice.label, c + 1)
                    relations[key] = relations.get(key, self.bdd.false) | (choice.relation & here)
                after[c + 1] |= here
                after[c] |= u & ~choice.enabled
            while len(after) > 1 and after[-1] == self.bdd.false:
                after.pop()
            counts[choice.label] = after
        return relations

    # ---- the model

    def model(self, file: str) -> SymbolicModel:
        """Encode, explore, and assemble the :class:`SymbolicModel`."""
        sem, bdd, enc = self.sem, self.bdd, self.enc
        choices, checks, range_checks = self.choices()
        relations = self.keyed(choices)
        enabled = _any(bdd, choices, "enabled")
        initial = bdd.true
        for v in self.variables:
            initial &= enc.eq(_group(v), _encode(v, v.init))
        reach = self.explore(initial, relations, checks + range_checks, enabled)
        deadlocks = reach & ~enabled
        if deadlocks != bdd.false:
            dtmc = sem.program.model_type == "dtmc"
            key = (0, 1) if dtmc else (len(sem.labels_order) + 1, 1)
            relations[key] = relations.get(key, bdd.false) | (deadlocks & self.frame(
                set(range(len(self.variables)))))
            count = int(bdd.count(deadlocks, nvars=len(self.state_vars)))
            sem.warnings.append(deadlock_warning(count))
        keys = sorted(k for k, t in relations.items() if t & reach != bdd.false)
        names = [UNLABELLED] + sem.labels_order + [DEADLOCK]
        actions = tuple(UNLABELLED if sem.program.model_type == "dtmc" else
                        names[label] if k == 1 else f"{names[label]}#{k}" for label, k in keys)
        trans = bdd.false
        for a, key in enumerate(keys):
            trans |= enc.eq("a", a) & relations[key] & reach
        observations, observation = self.observations(reach, actions, keys, relations)
        labels = self.label_sets(reach, initial, deadlocks)
        return SymbolicModel(
            enc=enc, name=PurePath(sem.file).stem or sem.file, actions=actions,
            state=self.state, states=reach, initial=initial, trans=trans,
            observations=observations, observation=observation, labels=labels,
            name_of=partial(_name_of, sem, self.variables),
            evaluate=partial(_evaluate, sem, enc, self.variables, labels, reach, file,
                             self.evaluator.max_values),
            check=partial(_check, sem, self.variables, labels, file),
            warnings=tuple(sem.warnings))

    def explore(self, initial: Bdd, relations: Mapping[tuple[int, int], Bdd],
                checks: list[_Check], enabled: Bdd) -> Bdd:
        r"""Reach = mu X. Init \/ \/_key Image(T_key, X), each layer checked before it is
        expanded (with ``fix_deadlocks=False``, no state of it may lack a choice)."""
        qvars = self.state_vars
        unprime = self.enc.unpriming(self.state)
        union = _any(self.bdd, checks, "states")
        if not self.sem.fix_deadlocks:
            checks = checks + [_Check(~enabled, lambda s: self.sem.deadlock_error(
                self.values_of(s)))]
            union |= ~enabled

        def post(frontier: Bdd) -> Bdd:
            self.layers.append(frontier)
            if frontier & union != self.bdd.false:
                self.raise_first(checks, frontier)
            image = self.bdd.false
            for relation in relations.values():
                image |= ops.image(relation, frontier, qvars, unprime)
            self.check_nodes(f"exploring layer {len(self.layers)}")
            return image

        return reachable(initial, post)[0]

    def observations(self, reach: Bdd, actions: tuple[str, ...], keys: list[tuple[int, int]],
                     relations: Mapping[tuple[int, int], Bdd]
                     ) -> tuple[tuple[str, ...], tuple[Bdd, ...]]:
        """The observation classes and their names (every state its own for an MDP or DTMC)."""
        if self.sem.program.model_type != "pomdp":
            codes = [code for layer in self.layers for code in self.enc.rows(layer, self.state)]
            names = tuple(_name_of(self.sem, self.variables, code) for code in codes)
            return names, tuple(map(self.cube, codes))
        classes: list[tuple[tuple, Bdd]] = [((), reach)]
        for name, _ in self.observables:
            value = self.evaluator.quoted_name(name)
            self.raise_first(self.evaluation_checks(value, reach), reach)
            classes = [(key + (v,), u & part) for key, u in classes
                       for v, part in value.parts.items() if u & part != self.bdd.false]
            self.check_nodes(f"splitting the states by observable {name}")
        depth = {key: next(i for i, layer in enumerate(self.layers) if layer & u != self.bdd.false)
                 for key, u in classes}
        classes.sort(key=lambda c: depth[c[0]])
        names = tuple(observation_text([n for n, _ in self.observables], key)
                      for key, _ in classes)
        if not self.sem.disabled_to_sink:
            enabled = [ops.exist(relations[k], self.enc.vars(self.state, primed=True)) & reach
                       for k in keys]
            self.check_consistent(names, [u for _, u in classes], actions, enabled)
        return names, tuple(u for _, u in classes)

    def cube(self, code: StateCode) -> Bdd:
        """The one state with the values ``code`` of the state groups."""
        u = self.bdd.true
        for group, k in zip(self.state, code):
            u &= self.enc.eq(group, k)
        return u

    def check_consistent(self, names: tuple[str, ...], classes: list[Bdd],
                         actions: tuple[str, ...], enabled: list[Bdd]) -> None:
        """States with one observation must enable the same actions (PRISM's rule)."""
        for name, z in zip(names, classes):
            if all(z & e in (self.bdd.false, z) for e in enabled):
                continue
            first = self.first(z)
            same = z
            for e in enabled:
                same &= e if ops.cofactor(e, first) == self.bdd.true else ~e
            other = self.first(z & ~same)
            shown = tuple(tuple(a for a, e in zip(actions, enabled)
                                if ops.cofactor(e, s) == self.bdd.true) for s in (first, other))
            raise self.sem.observation_conflict(
                (self.sem.state_text(self.values_of(first)),
                 self.sem.state_text(self.values_of(other))), name, shown)

    def label_sets(self, reach: Bdd, initial: Bdd, deadlocks: Bdd) -> dict[str, Bdd]:
        """The labels (file order), the Boolean observables, then "init" and "deadlock"."""
        sets = {}
        for name, _ in self.labels:
            value = self.evaluator.quoted_name(name)
            self.raise_first(self.evaluation_checks(value, reach), reach)
            sets[name] = value.holds(self.bdd) & reach
        for name, code in self.observables:
            if code.type == "bool":
                value = self.evaluator.quoted_name(name)
                sets[name] = value.holds(self.bdd) & reach
        sets.setdefault("init", initial)
        sets.setdefault("deadlock", deadlocks)
        return sets


def _leaf(enc: Encoding, var: Var) -> Value:
    """[[x = v]] = (v_x = v - l): a variable's partition."""
    group = _group(var)
    if var.type == "bool":
        return Value("bool", {False: enc.eq(group, 0), True: enc.eq(group, 1)}, {})
    return Value("int", {var.low + k: enc.eq(group, k) for k in range(var.high - var.low + 1)},
                 {})


def _values_of(enc: Encoding, variables: list[Var], assignment: Assignment) -> tuple:
    """The variables' values in a state."""
    return tuple(_decode(v, bits.expand(assignment, enc.bits(_group(v)))[0]) for v in variables)


def _name_of(sem: Semantics, variables: list[Var], code: StateCode) -> str:
    """``x=3, y=true`` for the values of the state groups."""
    return sem.state_text(tuple(_decode(v, k) for v, k in zip(variables, code)))


def _evaluate(sem: Semantics, enc: Encoding, variables: list[Var], labels: Mapping[str, Bdd],
              reach: Bdd, file: str, max_values: int, expr: Expr) -> Bdd:
    """The reachable states satisfying a Boolean property expression over the variables,
    constants and labels (``"name"``: any label of the model); names, labels and types are
    checked as the explicit engine checks them (the same messages); errors cite ``file``."""
    _check(sem, variables, labels, file, expr, "bool", FORMULA_EXPECTED)
    try:
        value = Evaluator(sem, enc.bdd, partial(_leaf, enc), labels.__getitem__,
                          max_values).value(expr)
    except InputError as err:
        raise refile(err, file) from None
    for err, u in masked(value.errors, reach).values():
        state = _values_of(enc, variables, pick(u, enc.vars(_group(v) for v in variables)))
        raise refile(_evaluation_error(sem, err, state), file)
    return value.holds(enc.bdd) & reach


def _check(sem: Semantics, variables: list[Var], labels: Mapping[str, Bdd], file: str,
           expr: Expr, kind: str, wrong: str) -> None:
    """``frontend.state_expressions.check_expression`` on this model: the explicit engine's messages
    for unknown names and labels and for types (``kind``, ``wrong``) in a property."""
    check_expression(expr, kind, wrong, [v.name for v in variables],
                     [v.init for v in variables], list(labels),
                     {name: code.value for name, code in sem.constant_values.items()}, file)


def _evaluation_error(sem: Semantics, err: Exception, state: tuple) -> InputError:
    """The explicit builder's error for an evaluation error in ``state``."""
    if isinstance(err, EvalError):
        return sem.evaluation_error(err, state)
    return sem.arithmetic_error(err, state)


def _group(var: Var) -> str:
    """The group of a variable (``v_`` keeps it apart from the engine's own groups)."""
    return f"v_{var.name}"


def _encode(var: Var, value: int | bool) -> int:
    """The bits' value for a variable's value (offset by the lower bound)."""
    return int(value) - (var.low if var.type == "int" else 0)


def _decode(var: Var, code: int) -> int | bool:
    """A variable's value from its bits' value."""
    return bool(code) if var.type == "bool" else var.low + code


def _any(bdd, items, attribute: str = "guard") -> Bdd:
    r"""\/ of one attribute of the items."""
    u = bdd.false
    for item in items:
        u |= getattr(item, attribute)
    return u


def _all(bdd, sets: list[Bdd]) -> Bdd:
    r"""/\ of the sets."""
    u = bdd.true
    for s in sets:
        u &= s
    return u

