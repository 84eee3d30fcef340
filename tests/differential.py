"""The standing differential harness (issue 8): random POMDPs checked by every oracle.

**Cases** (:func:`random_case`, a deterministic function of a seed and an index):

* *parity*: a random POMDP with priorities from {1,2}, {1,2,3}, {0..4}, {0..5} or {0,1};
* *objective*: a random model with a reachability, reach-avoid or safety objective
  (``explicit.objective.apply_objective``);
* *ltl*: a random model with random labels and a random LTL formula over them, translated by
  ``frontend.ltl.translate.translate``, multiplied with ``explicit.ltl_product.
  automaton_product`` and given priorities by ``explicit.objective.with_priorities``.

Models have 1 to 3 actions, successor sets of size 1 to 3, and an observation partition that is
random, random with a unique initial observation (ALGORITHM.md 9.3), all singletons (fully
observable) or a single class (blind); most have 3 to 6 states, some up to a few dozen.  The
same generator, driven by hypothesis instead of a seeded ``random.Random``, is the strategy
:func:`pomdps` of tests/test_random.py and tests/test_symbolic.py.

**Oracles** (:func:`run_oracles`), by name:

* ``explicit/M``: ``explicit.solver.solve`` with method M in auto, general and the fast paths
  that apply (reach and buchi, or buchi);
* ``symbolic-L/M``: ``symbolic.solver.solve_symbolic`` in every layout L of
  ``LAYOUTS``, the antichain one included (:func:`engine_methods` says which methods); skipped when
  the explicit product has more than :data:`SYMBOLIC_PRODUCT_LIMIT` states;
* ``bruteforce``: ``explicit.bruteforce.find_winning_controller`` on models of at most
  :data:`BRUTEFORCE_STATES` states that the explicit engine calls NO;
* ``mdp``: the MDP algorithm of tests/mdp_oracle.py on the model read as fully observable;
* ``storm``: Storm's qualitative policy search, its winning region and its exact MDP value
  (tests/test_storm_verdicts.py drives stormpy), on reachability objectives when asked;
* the independent checker ``explicit.check.check_controller`` on every YES controller.

**Rules** (:func:`disagreements`), each a :class:`Disagreement` naming its oracles: all engine
verdicts equal ``explicit/general``'s; symbolic methods and sizes (:data:`SIZES`) equal the
explicit ones of the same method; every YES comes with a controller the checker accepts; a
brute-force winner implies YES; the MDP verdict equals ours on fully observable models and
is YES wherever ours is; Storm's yes (search or region) implies ours; Storm's MDP value is 1
iff the MDP oracle says YES; no oracle raises.

A disagreement is shrunk (:func:`shrink`: reachable part, delete states and actions, merge
observations, drop successors, lower priorities, while it persists) and written as a PPS file
(``frontend/pps.py``) whose NAME is the one-line comment (:func:`write_reproducer`).
"""

from __future__ import annotations

import hashlib
import importlib.util
import random
import tempfile
import time
import traceback
from collections.abc import Callable, Collection, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path
from typing import Any, Protocol, TypeVar

from hypothesis import strategies as st

from almostsure.explicit.bruteforce import find_winning_controller
from almostsure.explicit.check import check_controller
from almostsure.explicit.cobuchi import to_mask_pomdp
from almostsure.frontend.priorities import PriorityClass, classify, normalise
from almostsure.explicit.ltl_product import automaton_product
from almostsure.frontend.objectives import KINDS, Objective
from almostsure.explicit.objective import apply_objective, with_priorities
from almostsure.frontend.state_expressions import states_satisfying
from almostsure.explicit.solver import fast_path, solve
from almostsure.frontend.ir import Controller, ExplicitModel, ExplicitPomdp
from almostsure.frontend.limits import StateLimitReached
from almostsure.frontend.ltl.translate import atom_expressions, translate
from almostsure.frontend.pps import read_pps
from almostsure.frontend.prism_ast import LabelRef, Pos
from almostsure.frontend.props import (And, Atom, BoolConst, Eventually, Formula, Globally, Iff, Implies,
                            Next, Not, Or, Release, StrongRelease, Until, WeakUntil, Xor, show)
from tests.mdp_oracle import mdp_parity_wins
from almostsure.symbolic.solver import solve_symbolic
from almostsure.symbolic.solver import LAYOUTS as SOLVER_LAYOUTS
from almostsure.symbolic.layouts import GUESS_LAYOUTS

LAYOUTS = tuple(layout for layout in SOLVER_LAYOUTS if layout != "auto")
"""Every layout of the symbolic engine ("auto" only chooses among them)."""

T = TypeVar("T")

PRIORITY_SETS = [(1, 2), (1, 2, 3), (0, 1, 2, 3, 4), (0, 1)]
HARNESS_PRIORITY_SETS = (*PRIORITY_SETS, (0, 1, 2, 3, 4, 5))
PARTITIONS = ("random", "unique-initial", "singletons", "blind")
LABELS = ("p", "q", "r")
REACH_KINDS = ("reach", "reach_avoid")
SIZES = ("states", "reduced_states", "supports", "max_support", "product_states",
         "controller_nodes")
REFERENCE = "explicit/general"
SUPPORT_LIMIT = 150
GUESS_LIMIT = 3000
"""Bounds on the belief supports of a case (:func:`tractable`): beyond them one explicit
solve takes seconds to minutes (a blind 27-state model: 2798 supports, 425 s)."""
SYMBOLIC_PRODUCT_LIMIT = 3000
"""Explicit product states above which the symbolic engine is not run (its layouts take
seconds there, against milliseconds on the usual case)."""
BRUTEFORCE_STATES = 8
BRUTEFORCE_LIMIT = 300
STORM_SECONDS = 30.0
REGRESSIONS = Path(__file__).resolve().parent / "regressions"
POS = Pos(1, 1)


# ---- random choices -----------------------------------------------------------------------


class Draw(Protocol):
    """Where the random choices of a generator come from."""

    def integer(self, low: int, high: int) -> int:
        """An integer in low..high (both included)."""

    def choice(self, options: Sequence[T]) -> T:
        """One of ``options``."""

    def subset(self, size: int, low: int, high: int) -> frozenset[int]:
        """A set of ``low`` to ``high`` distinct elements of range(size)."""


class RandomDraw:
    """Choices from a seeded :class:`random.Random`."""

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng

    def integer(self, low: int, high: int) -> int:
        return self.rng.randint(low, high)

    def choice(self, options: Sequence[T]) -> T:
        return self.rng.choice(options)

    def subset(self, size: int, low: int, high: int) -> frozenset[int]:
        return frozenset(self.rng.sample(range(size), self.rng.randint(low, min(high, size))))


class HypothesisDraw:
    """Choices from the ``draw`` of a hypothesis composite strategy (so they shrink)."""

    def __init__(self, draw: Callable[[st.SearchStrategy], Any]) -> None:
        self.draw = draw

    def integer(self, low: int, high: int) -> int:
        return self.draw(st.integers(low, high))

    def choice(self, options: Sequence[T]) -> T:
        return self.draw(st.sampled_from(options))

    def subset(self, size: int, low: int, high: int) -> frozenset[int]:
        return frozenset(self.draw(st.sets(st.integers(0, size - 1), min_size=low,
                                           max_size=min(high, size))))


# ---- generators -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Shape:
    """Ranges (both ends included) of a random model."""

    states: tuple[int, int] = (3, 6)
    actions: tuple[int, int] = (2, 2)
    classes: tuple[int, int] = (1, 3)
    successors: tuple[int, int] = (1, 3)
    priority_sets: tuple[tuple[int, ...], ...] = tuple(PRIORITY_SETS)
    partitions: tuple[str, ...] = ("unique-initial",)


@dataclass(frozen=True)
class Structure:
    """States, actions, observations and successor sets of a random model (initial state 0)."""

    num_states: int
    actions: tuple[str, ...]
    num_observations: int
    observation: tuple[int, ...]
    successors: tuple[tuple[frozenset[int], ...], ...]

    @property
    def states(self) -> tuple[str, ...]:
        return tuple(f"s{i}" for i in range(self.num_states))

    @property
    def observations(self) -> tuple[str, ...]:
        return tuple(f"z{i}" for i in range(self.num_observations))


def random_partition(draw: Draw, n: int, kind: str, classes: tuple[int, int]) -> tuple[int, ...]:
    """Observation of each of ``n`` states; "unique-initial" gives state 0 class 0 alone."""
    if kind == "singletons":
        return tuple(range(n))
    if kind == "blind":
        return (0,) * n
    k = draw.integer(*classes)
    if kind == "unique-initial":
        return (0,) + tuple(draw.integer(1, k) for _ in range(n - 1))
    return tuple(draw.integer(0, k - 1) for _ in range(n))


def random_structure(draw: Draw, shape: Shape, n: int, partition: str) -> Structure:
    """Observations and successor sets of a model with ``n`` states."""
    observation = random_partition(draw, n, partition, shape.classes)
    actions = tuple("abc"[:draw.integer(*shape.actions)])
    low, high = shape.successors
    successors = tuple(tuple(draw.subset(n, low, high) for _ in actions) for _ in range(n))
    return Structure(n, actions, max(observation) + 1, observation, successors)


def random_pomdp(draw: Draw, shape: Shape = Shape()) -> ExplicitPomdp:
    """A random parity POMDP of the given shape (initial state s0)."""
    n = draw.integer(*shape.states)
    priorities = draw.choice(shape.priority_sets)
    partition = draw.choice(shape.partitions)
    structure = random_structure(draw, shape, n, partition)
    return ExplicitPomdp(
        name="random", states=structure.states, actions=structure.actions,
        observations=structure.observations, observation=structure.observation,
        priority=tuple(draw.choice(priorities) for _ in range(n)), initial=0,
        successors=structure.successors)


def random_model(draw: Draw, shape: Shape, labels: Sequence[str] = ()) -> ExplicitModel:
    """A random model with uniform distributions over random successor sets and random
    ``labels`` (each a random set of states)."""
    n = draw.integer(*shape.states)
    structure = random_structure(draw, shape, n, draw.choice(shape.partitions))
    transitions = tuple(tuple(tuple((t, 1 / len(succ)) for t in sorted(succ)) for succ in row)
                        for row in structure.successors)
    return ExplicitModel(
        name="random", states=structure.states, actions=structure.actions,
        observations=structure.observations, observation=structure.observation, initial=0,
        transitions=transitions, labels={name: draw.subset(n, 0, n) for name in labels})


def random_objective(draw: Draw, n: int, kind: str) -> Objective:
    """A random objective of ``kind`` on ``n`` states, with a non-empty target (or avoid set,
    for safety) that leaves some state outside."""
    chosen = draw.subset(n, 1, max(1, n - 1))
    if kind == "safety":
        return Objective(kind, frozenset(), chosen)
    rest = [s for s in range(n) if s not in chosen]
    avoid = draw.subset(len(rest), 0, len(rest)) if kind == "reach_avoid" and rest else set()
    return Objective(kind, chosen, frozenset(rest[i] for i in avoid))


UNARY = (Not, Next, Eventually, Globally)
BINARY = (And, Or, Implies, Iff, Xor, Until, WeakUntil, Release, StrongRelease)


def random_formula(draw: Draw, aps: Sequence[str], depth: int) -> Formula:
    """A random LTL tree over the labels ``aps`` with every operator, at most ``depth`` deep."""
    if depth == 0 or draw.integer(0, 3 * depth) == 0:
        pick = draw.integer(0, 2 * len(aps))
        if pick < 2 * len(aps):
            return Atom(LabelRef(aps[pick % len(aps)], POS))
        return BoolConst(draw.choice((True, False)), POS)
    if draw.integer(0, 2) == 0:
        return draw.choice(UNARY)(random_formula(draw, aps, depth - 1), POS)
    return draw.choice(BINARY)(random_formula(draw, aps, depth - 1),
                               random_formula(draw, aps, depth - 1), POS)


def ltl_pomdp(model: ExplicitModel, formula: Formula) -> ExplicitPomdp:
    """The parity POMDP of ``formula`` on ``model``: translate, product, priorities."""
    ap_states = {name: states_satisfying(model, expr)
                 for name, expr in atom_expressions(formula).items()}
    product, priority = automaton_product(model, translate(formula), ap_states)
    return with_priorities(product, priority)


@st.composite
def pomdps(draw: Callable[[st.SearchStrategy], Any],
           priority_sets: Sequence[tuple[int, ...]] = PRIORITY_SETS,
           classes: tuple[int, int] = (1, 3)) -> ExplicitPomdp:
    """Hypothesis strategy: 3 to 6 states, 2 actions, ``classes`` observation classes plus a
    unique initial observation, successor sets of size 1 to 3, priorities from one of
    ``priority_sets`` (ALGORITHM.md 9.3)."""
    return random_pomdp(HypothesisDraw(draw), Shape(priority_sets=tuple(priority_sets),
                                                   classes=classes))


def fully_observable(g: ExplicitPomdp) -> ExplicitPomdp:
    """``g`` with every state its own observation."""
    return replace(g, observations=tuple(f"z{s}" for s in range(g.num_states)),
                   observation=tuple(range(g.num_states)))


# ---- cases ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One random parity POMDP and a line saying how it was made."""

    pomdp: ExplicitPomdp
    origin: str


def case_shape(draw: Draw, max_states: int) -> Shape:
    """Sizes: mostly 3 to 6 states, some 7 to 12, a few up to ``max_states``; larger models get
    more observation classes (fewer, smaller belief supports)."""
    roll = draw.integer(0, 19)
    low, high = (3, 6) if roll < 13 else (7, 12) if roll < 18 else (13, 30)
    low, high = min(low, max_states), min(high, max_states)
    classes = (1, 3) if high <= 6 else (max(2, low // 4), max(3, high // 2))
    return Shape(states=(low, high), actions=(1, 3), classes=classes,
                 priority_sets=HARNESS_PRIORITY_SETS, partitions=PARTITIONS)


def random_case(seed: int, index: int, reach: bool = False) -> Case:
    """Case ``index`` of the run with ``seed`` (45% parity, 30% objective, 25% LTL; with
    ``reach`` a reachability or reach-avoid objective, the kinds Storm can check): the first
    drawn from the seeded generator that is :func:`tractable`."""
    draw = RandomDraw(random.Random(f"{seed}/{index}"))
    while True:
        case = draw_case(draw, f"seed {seed} case {index}", reach)
        if tractable(case.pomdp):
            return case


def tractable(g: ExplicitPomdp) -> bool:
    """At most :data:`SUPPORT_LIMIT` reachable belief supports Y, and at most
    :data:`GUESS_LIMIT` pairs (Y, R) with R a subset of Y (the guesses of G-hat)."""
    try:
        supports = to_mask_pomdp(g).reachable_supports(max_states=SUPPORT_LIMIT)
    except StateLimitReached:
        return False
    return sum(1 << y.bit_count() for y in supports) <= GUESS_LIMIT


def draw_case(draw: Draw, where: str, reach: bool) -> Case:
    """One random case (see :func:`random_case`)."""
    if reach:
        return objective_case(draw, where, draw.choice(REACH_KINDS))
    roll = draw.integer(0, 19)
    if roll < 9:
        return Case(random_pomdp(draw, case_shape(draw, 30)), f"{where}: parity")
    if roll < 14:
        return ltl_case(draw, where)
    return objective_case(draw, where, draw.choice(KINDS))


def objective_case(draw: Draw, where: str, kind: str) -> Case:
    """A random model with a random objective of ``kind``."""
    model = random_model(draw, case_shape(draw, 30))
    objective = random_objective(draw, model.num_states, kind)
    return Case(apply_objective(model, objective),
                f"{where}: {kind} target {show_set(objective.target)} avoid "
                f"{show_set(objective.avoid)}")


def ltl_case(draw: Draw, where: str) -> Case:
    """A random model of at most 8 states with random labels and a random LTL formula."""
    aps = LABELS[:draw.integer(1, len(LABELS))]
    model = random_model(draw, case_shape(draw, 8), aps)
    formula = random_formula(draw, aps, draw.integer(1, 3))
    labels = " ".join(f"{name}={show_set(model.labels[name])}" for name in aps)
    return Case(ltl_pomdp(model, formula), f"{where}: LTL {show(formula)} with {labels}")


def show_set(states: Collection[int]) -> str:
    """``{s1,s4}``."""
    return "{" + ",".join(f"s{s}" for s in sorted(states)) + "}"


# ---- oracles ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Answer:
    """What one oracle says about one POMDP.

    ``verdict`` is None where the oracle makes no claim (no brute-force winner) or raised
    (``error``); ``checked`` is the checker's explanation of a rejected YES controller, ""
    when it accepts, None when nothing was checked.
    """

    verdict: bool | None
    method: str = ""
    stats: Mapping[str, Any] = field(default_factory=dict)
    controller: Controller | None = None
    checked: str | None = None
    error: str = ""


NO_ANSWER = Answer(None)


def engine_methods(g: ExplicitPomdp) -> tuple[list[str], dict[str, list[str]]]:
    """The explicit methods to run on ``g``, and the symbolic ones by layout.

    Explicit: general, auto and every fast path that applies.  Symbolic: general in the
    layouts with recurrence guesses (``GUESS_LAYOUTS``), and auto (the fast path) where a
    fast path applies or the priorities are trivial, in every layout.  (Without a fast path
    auto runs what general runs; the symbolic Buchi path on reachability objectives is left
    to the Buchi objectives, to keep a case near 100 ms.)
    """
    priorities = normalise(g.priority)
    kind = fast_path(g, priorities)
    fast = {"reach": ["reach", "buchi"], "buchi": ["buchi"], None: []}[kind]
    trivial = classify(priorities) in (PriorityClass.ALL_EVEN, PriorityClass.ALL_ODD)
    symbolic = {layout: (["general"] if layout in GUESS_LAYOUTS and not trivial else []) +
                (["auto"] if kind or trivial else []) for layout in LAYOUTS}
    return ["general", "auto", *fast], symbolic


def _checked(g: ExplicitPomdp, answer: Answer) -> Answer:
    """``answer`` with the checker's opinion of its controller, if it says YES."""
    if not answer.verdict:
        return answer
    if answer.controller is None:
        return replace(answer, checked="YES without a controller")
    try:
        result = check_controller(g, answer.controller)
    except Exception as error:  # noqa: BLE001 - a crash is a finding
        return replace(answer, checked=f"the checker raised {_describe(error)}")
    return replace(answer, checked="" if result.ok else result.explain())


def _describe(error: Exception) -> str:
    """``Type: message at file:line`` of the innermost frame."""
    frame = traceback.extract_tb(error.__traceback__)[-1]
    return f"{type(error).__name__}: {error} at {frame.filename}:{frame.lineno}"


def _engine(solution: Any) -> Answer:
    return Answer(solution.verdict, solution.method, dict(solution.stats), solution.controller)


def _bruteforce(g: ExplicitPomdp) -> Answer:
    winner = find_winning_controller(g, limit=BRUTEFORCE_LIMIT)
    return Answer(True if winner is not None else None,
                  stats={"nodes": winner.num_nodes} if winner is not None else {})


def storm_available() -> bool:
    """Is stormpy installed?"""
    return importlib.util.find_spec("stormpy") is not None


def reach_target(g: ExplicitPomdp) -> frozenset[int] | None:
    """T = p^-1(0) (normalised) if the reachability fast path applies to ``g``, else None."""
    priorities = normalise(g.priority)
    if fast_path(g, priorities) != "reach":
        return None
    return frozenset(s for s, p in enumerate(priorities) if p == 0)


def prism_text(g: ExplicitPomdp, target: Collection[int]) -> str:
    """``g`` as a PRISM POMDP with uniform distributions: variable s the state, observable o
    its observation, label "goal" the states of ``target``."""
    n, z = g.num_states, len(g.observations)
    lines = ["pomdp", "observables o endobservables", "module m",
             f"  s : [0..{n - 1}] init {g.initial};",
             f"  o : [0..{z - 1}] init {g.observation[g.initial]};"]
    for s, row in enumerate(g.successors):
        for a, succ in enumerate(row):
            p = Fraction(1, len(succ))
            moves = " + ".join(f"{p}:(s'={t})&(o'={g.observation[t]})" for t in sorted(succ))
            lines.append(f"  [act{a}] s={s} -> {moves};")
    goal = " | ".join(f"s={s}" for s in sorted(target))
    return "\n".join([*lines, "endmodule", f'label "goal" = {goal};', ""])


def _storm(g: ExplicitPomdp, target: frozenset[int]) -> Answer:
    """Storm's search, region and exact MDP value on ``g`` as a reachability POMDP."""
    from tests.test_storm_verdicts import Row, StormRun  # noqa: PLC0415 - needs stormpy

    prop = 'Pmax=? [ F "goal" ]'
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "case.prism"
        path.write_text(prism_text(g, target), encoding="utf-8")
        found = StormRun(path, Row(str(path), "", prop, False, False, None, ""), True,
                         STORM_SECONDS).result()
    if "search" not in found:
        return Answer(None, error=found.get("error", "timeout"))
    return Answer(found["search"] or found["region"], stats=found)


def run_oracles(g: ExplicitPomdp, only: Collection[str] | None = None, storm: bool = False,
                times: dict[str, float] | None = None) -> dict[str, Answer]:
    """Every oracle that applies to ``g`` (or only those named in ``only``, plus the
    reference); Storm only if ``storm`` and the objective is reachability.  ``times``
    collects the seconds per oracle."""
    times = {} if times is None else times
    answers: dict[str, Answer] = {}
    wanted = (lambda name: True) if only is None else (lambda name: name in only or
                                                       name == REFERENCE)

    def ask(name: str, oracle: Callable[[], Answer]) -> None:
        if not wanted(name):
            return
        start = time.perf_counter()
        try:
            answers[name] = oracle()
        except Exception as error:  # noqa: BLE001 - a crash is a finding
            answers[name] = Answer(None, error=_describe(error))
        times[name] = times.get(name, 0.0) + time.perf_counter() - start

    explicit_methods, symbolic_methods = engine_methods(g)
    for method in explicit_methods:
        ask(f"explicit/{method}", lambda: _engine(solve(g, method=method)))
    reference = answers.get(REFERENCE, NO_ANSWER)
    if reference.stats.get("product_states", 0) <= SYMBOLIC_PRODUCT_LIMIT:
        for layout, methods in symbolic_methods.items():
            for method in methods:
                ask(f"symbolic-{layout}/{method}",
                    lambda: _engine(solve_symbolic(g, layout=layout, method=method)))
    start = time.perf_counter()
    answers.update((name, _checked(g, answer)) for name, answer in list(answers.items()))
    times["checker"] = times.get("checker", 0.0) + time.perf_counter() - start
    ask("mdp", lambda: Answer(mdp_parity_wins(fully_observable(g))))
    if reference.verdict is False and g.num_states <= BRUTEFORCE_STATES:
        ask("bruteforce", lambda: _bruteforce(g))
    target = reach_target(g)
    if storm and target is not None:
        ask("storm", lambda: _storm(g, target))
    return answers


# ---- comparison ------------------------------------------------------------------------------


RULES = ("crash", "verdict", "checker", "bruteforce", "mdp", "storm", "storm-mdp", "method",
         "sizes")
"""The rules of :func:`disagreements`, in the order their findings are reported (and the first
one shrunk)."""


@dataclass(frozen=True)
class Disagreement:
    """A broken rule: which rule, which oracles, what exactly."""

    rule: str
    oracles: tuple[str, ...]
    detail: str

    @property
    def signature(self) -> tuple[str, tuple[str, ...]]:
        """Rule and oracles: what must persist while shrinking."""
        return self.rule, self.oracles

    def __str__(self) -> str:
        return f"{self.rule}: {' vs '.join(self.oracles)}: {self.detail}"


def is_fully_observable(g: ExplicitPomdp) -> bool:
    """Does every observation class have at most one state?"""
    return len(set(g.observation)) == g.num_states


def disagreements(g: ExplicitPomdp, answers: Mapping[str, Answer]) -> list[Disagreement]:
    """Every rule of the module docstring that ``answers`` break."""
    found = [Disagreement("crash", (name,), a.error) for name, a in answers.items() if a.error]
    engines = {name: a for name, a in answers.items()
               if name.startswith(("explicit/", "symbolic-")) and not a.error}
    ours = engines.get(REFERENCE)
    for name, answer in engines.items():
        if answer.checked:
            found.append(Disagreement("checker", (name,), answer.checked))
        if ours is not None and name != REFERENCE and answer.verdict is not ours.verdict:
            found.append(Disagreement("verdict", (REFERENCE, name),
                                      f"{ours.verdict} vs {answer.verdict}"))
        found += _size_disagreements(name, answer, engines)
    if ours is not None:
        found += _reference_disagreements(g, ours.verdict, answers)
    return sorted(found, key=lambda d: RULES.index(d.rule))


def _size_disagreements(name: str, answer: Answer,
                        engines: Mapping[str, Answer]) -> list[Disagreement]:
    """A symbolic answer against the explicit one of the same method: method and sizes."""
    if not name.startswith("symbolic-"):
        return []
    twin = f"explicit/{name.split('/')[1]}"
    explicit = engines.get(twin)
    if explicit is None:
        return []
    found = []
    if answer.method != explicit.method:
        found.append(Disagreement("method", (twin, name), f"{explicit.method} vs {answer.method}"))
    for key in SIZES:
        mine, theirs = answer.stats.get(key), explicit.stats.get(key)
        if mine is not None and theirs is not None and mine != theirs:
            found.append(Disagreement("sizes", (twin, name), f"{key} {theirs} vs {mine}"))
    return found


def _reference_disagreements(g: ExplicitPomdp, ours: bool,
                             answers: Mapping[str, Answer]) -> list[Disagreement]:
    """Brute force, the MDP algorithm and Storm against our verdict ``ours``."""
    brute, mdp, storm = (answers.get(name, NO_ANSWER) for name in ("bruteforce", "mdp", "storm"))
    exact = is_fully_observable(g)
    broken = [("bruteforce", brute.verdict and not ours, "a brute-force winner, we say NO"),
              ("mdp", mdp.verdict is not None and (mdp.verdict is not ours if exact
                                                   else ours and not mdp.verdict),
               f"MDP {mdp.verdict}, we say {ours}"),
              ("storm", storm.verdict and not ours, f"Storm says yes ({dict(storm.stats)})")]
    found = [Disagreement(rule, (REFERENCE, rule), detail) for rule, bad, detail in broken if bad]
    value = storm.stats.get("mdp")
    if value is not None and mdp.verdict is not None and (value == "1") is not mdp.verdict:
        found.append(Disagreement("storm-mdp", ("mdp", "storm"),
                                  f"Storm's MDP value {value}, MDP oracle {mdp.verdict}"))
    return found


# ---- shrinking -------------------------------------------------------------------------------


def restricted(g: ExplicitPomdp, keep: Sequence[int]) -> ExplicitPomdp:
    """``g`` on the states ``keep`` (which hold the initial state), in that order; successor
    sets lose the other states, and one left empty becomes a self-loop; unused observations
    are dropped."""
    new = {old: i for i, old in enumerate(keep)}
    observations = sorted({g.observation[s] for s in keep})
    obs_new = {old: i for i, old in enumerate(observations)}
    successors = tuple(tuple(frozenset(new[t] for t in succ if t in new) or frozenset({new[s]})
                             for succ in g.successors[s]) for s in keep)
    return replace(g, states=tuple(g.states[s] for s in keep),
                   observations=tuple(g.observations[z] for z in observations),
                   observation=tuple(obs_new[g.observation[s]] for s in keep),
                   priority=tuple(g.priority[s] for s in keep), initial=new[g.initial],
                   successors=successors)


def reachable_part(g: ExplicitPomdp) -> list[int]:
    """The states reachable from the initial state, in index order."""
    seen, stack = {g.initial}, [g.initial]
    while stack:
        for succ in g.successors[stack.pop()]:
            for t in succ - seen:
                seen.add(t)
                stack.append(t)
    return sorted(seen)


def smaller(g: ExplicitPomdp) -> Iterator[ExplicitPomdp]:
    """Candidate simplifications of ``g``, larger steps first."""
    n = g.num_states
    reachable = reachable_part(g)
    if len(reachable) < n:
        yield restricted(g, reachable)
    for s in reversed(range(n)):
        if s != g.initial:
            yield restricted(g, [t for t in range(n) if t != s])
    for a in range(len(g.actions)) if len(g.actions) > 1 else ():
        yield replace(g, actions=g.actions[:a] + g.actions[a + 1:],
                      successors=tuple(row[:a] + row[a + 1:] for row in g.successors))
    used = sorted(set(g.observation))
    for i, z in enumerate(used):
        for other in used[:i]:
            yield restricted(replace(g, observation=tuple(other if o == z else o
                                                          for o in g.observation)), range(n))
    for s, row in enumerate(g.successors):
        for a, succ in enumerate(row):
            for t in sorted(succ) if len(succ) > 1 else ():
                yield replace(g, successors=_set_row(g.successors, s, a, succ - {t}))
    for s, p in enumerate(g.priority):
        if p > 0:
            yield replace(g, priority=g.priority[:s] + (p - 1,) + g.priority[s + 1:])


def _set_row(successors: tuple[tuple[frozenset[int], ...], ...], s: int, a: int,
             succ: frozenset[int]) -> tuple[tuple[frozenset[int], ...], ...]:
    row = successors[s][:a] + (succ,) + successors[s][a + 1:]
    return successors[:s] + (row,) + successors[s + 1:]


def shrink(g: ExplicitPomdp, keeps: Callable[[ExplicitPomdp], bool],
           budget: int = 3000) -> ExplicitPomdp:
    """Greedy shrinking: take the first candidate of :func:`smaller` on which ``keeps`` holds,
    until none does (or ``budget`` candidates were tried)."""
    tried = 0
    improved = True
    while improved and tried < budget:
        improved = False
        for candidate in smaller(g):
            tried += 1
            if keeps(candidate):
                g, improved = candidate, True
                break
            if tried >= budget:
                break
    return g


def persists(target: Disagreement, storm: bool) -> Callable[[ExplicitPomdp], bool]:
    """Does a model still show ``target``'s rule between ``target``'s oracles?"""
    def keeps(g: ExplicitPomdp) -> bool:
        answers = run_oracles(g, only=target.oracles, storm=storm and "storm" in target.oracles)
        return any(d.signature == target.signature for d in disagreements(g, answers))
    return keeps


# ---- reproducers -----------------------------------------------------------------------------


def pps_text(g: ExplicitPomdp, comment: str) -> str:
    """``g`` in the PPS format of frontend/pps.py with states s0.., observations z0.. and
    actions a0.. (names are not interpreted), and ``comment`` as its NAME."""
    name = comment.translate(str.maketrans("[]#", "()%")).replace("\n", " ")
    states = ", ".join(f"{{s{s};{g.priority[s]};z{g.observation[s]};"
                       f"{'T' if s == g.initial else 'F'}}}" for s in range(g.num_states))
    lines = [f"NAME: [{name}] #",
             f"OBSERVATIONS: [{', '.join(f'z{z}' for z in range(len(g.observations)))}] #",
             f"STATES: [{states}] #",
             f"ACTIONS: [{', '.join(f'a{a}' for a in range(len(g.actions)))}] #"]
    lines += [f"TRANSITIONS: [s{s}, a{a}, {{{';'.join(f's{t}' for t in sorted(succ))}}}] #"
              for s, row in enumerate(g.successors) for a, succ in enumerate(row)]
    return "\n".join(lines) + "\n"


def write_reproducer(g: ExplicitPomdp, comment: str, folder: Path = REGRESSIONS) -> Path:
    """Write ``g`` as a PPS file named by its rule (the comment's first word) and content."""
    text = pps_text(g, comment)
    digest = hashlib.sha256(text.encode()).hexdigest()[:10]
    path = folder / f"{comment.split(':')[0]}-{digest}.txt"
    folder.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def reproducers(folder: Path = REGRESSIONS) -> list[Path]:
    """The reproducer files of ``folder``."""
    return sorted(folder.glob("*.txt"))


def read_reproducer(path: Path) -> ExplicitPomdp:
    """A reproducer file as a parity POMDP."""
    return read_pps(path)


# ---- one case, end to end --------------------------------------------------------------------


@dataclass
class CaseResult:
    """The outcome of :func:`check_case`: which oracles ran, how long, what disagreed."""

    origin: str
    oracles: list[str]
    times: dict[str, float]
    cpu_s: float
    disagreements: list[str]
    reproducer: str | None = None


def storm_case(index: int, storm_every: int) -> bool:
    """Is case ``index`` one of the reachability cases Storm runs on (every ``storm_every``-th;
    0: none)?"""
    return storm_every > 0 and index % storm_every == 0


def check_case(seed: int, index: int, storm_every: int = 0,
               folder: Path | None = REGRESSIONS) -> CaseResult:
    """Generate case ``index`` of ``seed``, run every oracle on it, compare; on a disagreement
    shrink the model and write a reproducer to ``folder`` (None: do not write)."""
    storm = storm_case(index, storm_every) and storm_available()
    case = random_case(seed, index, reach=storm_case(index, storm_every))
    return check_pomdp(case.pomdp, case.origin, storm, folder)


def check_pomdp(g: ExplicitPomdp, origin: str, storm: bool,
                folder: Path | None = REGRESSIONS) -> CaseResult:
    """:func:`check_case` on a given model (``cpu_s``: processor seconds of this process,
    Storm's own process not included)."""
    start = time.process_time()
    times: dict[str, float] = {}
    answers = run_oracles(g, storm=storm, times=times)
    found = disagreements(g, answers)
    ran = sorted(answers) + ["checker"]
    result = CaseResult(origin, ran, times, 0.0, [str(d) for d in found])
    if found and folder is not None:
        small = shrink(g, persists(found[0], storm))
        again = disagreements(small, run_oracles(small, storm=storm)) or found[:1]
        comment = f"{'; '.join(str(d) for d in again)} (shrunk from {origin})"
        result.reproducer = str(write_reproducer(small, comment, folder))
    result.cpu_s = time.process_time() - start
    return result
