"""The library API: a request (plain values) in, a result object out; the command line is a
thin layer over it.

    request = Request(file="grid.prism", const=("N=8",), prop=('Pmax=? [F "goal"]',))
    result = solve(request)             # load -> engine -> verdict -> independent check
    result.verdict, result.stats, result.controller, result.certificate, result.explanation

``solve`` runs the pipeline of the command line's ``check``: the model and its objective are
read (PRISM programs straight to BDDs where the symbolic engine takes them), the engine is
chosen (:func:`choose_engine`), the verdict is computed, and every YES is checked
independently (the controller by the product-chain checker of ``explicit/check.py``, an
antichain certificate by ``symbolic/certificate.py``) before it is returned.
"""

from __future__ import annotations

import contextlib
import json
import random
import time
from contextlib import contextmanager
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

from almostsure.frontend.controller_dot import controller_to_dot
from almostsure.frontend.controller_json import controller_text, read_controller, read_json_object
from almostsure.frontend.errors import InputError
from almostsure.frontend.formats import format_of
from almostsure.frontend.textfile import given_texts
from almostsure.frontend.ir import Controller
from almostsure.frontend.limits import LimitReached, Limits, peak_resident_mb
from almostsure.frontend.outputs import OUTPUT_OPTIONS, OutputSet
from almostsure.frontend.pipeline import Progress, Solution
from almostsure.frontend.output_controller import controller_fields
from almostsure.frontend.report import verdict_reason

from .explanation import explanation, has_sink, objective_text


if TYPE_CHECKING:
    from .loading import Loaded
    from .loading_symbolic import SymbolicLoaded


ENGINES = ("auto", "explicit", "symbolic")
"""auto: the antichain layout of the symbolic engine where :func:`choose_engine`'s measured
rule picks it (a PRISM program with a reachability or Büchi objective, large observation
classes, many supports), the explicit engine otherwise or when the antichain budget runs out."""

PROBE_BUDGET_S = 2.0
"""``auto`` gives the symbolic encoding of a PRISM program and the layout rule this long
(the CAV'21 gridstorm models and the unknown-start grid up to N = 256 take well under a
second); past it the explicit engine reads the model."""

CHECK_LISTED_STATES = 100_000
"""With a certificate, the listed controller is also given to the product-chain checker
(which builds the model state by state) up to this many model states."""


@dataclass(frozen=True, kw_only=True)
class Request:
    """What to solve and how: the model file and its objective (the command line's model
    options, same names), the engine and its options.

    ``file`` is a path (``-``: standard input); with ``text``, the model is that string and
    ``file`` only names it (its suffix gives the format, messages cite it).  Exactly one
    objective: ``prop`` (one property text), ``props``
    (+ ``property``), ``ltl``, ``hoa``, ``parity``, or ``target``/``avoid`` (Cassandra);
    PPS files carry their priorities.
    """

    file: str
    text: str | None = None
    const: tuple[str, ...] = ()
    prop: tuple[str, ...] | None = None
    props: str | None = None
    property: str | None = None
    ltl: str | None = None
    ltl_backend: str = "own"
    hoa: str | None = None
    parity: str | None = None
    target: str | None = None
    avoid: str | None = None
    no_fix_deadlocks: bool = False
    disabled_to_sink: bool = False
    max_states: int | None = None
    engine: str = "auto"
    method: str = "auto"
    layout: str | None = None
    reorder: bool = False
    max_nodes: int | None = None
    check: bool = True
    raw_controller: bool = False
    printed_warnings: set[str] = field(default_factory=set, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ValueError(f"unknown engine {self.engine!r}; expected one of "
                             f"{', '.join(ENGINES)}")
        if self.engine == "auto" and (self.layout is not None or self.reorder):
            object.__setattr__(self, "engine", "symbolic")   # a layout names the engine
        if self.engine == "explicit":
            given = [f"--{name.replace('_', '-')}" for name in ("layout", "max_nodes")
                     if getattr(self, name) is not None] + (["--reorder"] if self.reorder
                                                            else [])
            if given:
                raise InputError(f"{', '.join(given)} apply to --engine symbolic only",
                                 self.file)


REQUEST_FIELDS = tuple(f.name for f in fields(Request) if f.name != "printed_warnings")


def request_of(options: Any) -> Request:
    """A :class:`Request` from any object with the request's attributes (the command line's
    parsed options); lists become tuples, missing attributes keep their defaults."""
    values = {name: getattr(options, name) for name in REQUEST_FIELDS if hasattr(options, name)}
    for name in ("const", "prop"):
        if isinstance(values.get(name), list):
            values[name] = tuple(values[name])
    if "no_check" in vars(options):
        values["check"] = not options.no_check
    shared = vars(options).setdefault("printed_warnings", set())
    return Request(**values, printed_warnings=shared)


@dataclass(frozen=True, kw_only=True)
class Result:
    """A decided request: the verdict with its reason, the sizes and statistics, the times
    per phase, the witness (controller and, for the antichain layout, certificate) and how it
    was checked.  ``engine`` is the engine that answered (``auto`` resolved)."""

    request: Request
    loaded: Loaded | SymbolicLoaded
    solution: Solution
    engine: str
    checked: bool | None
    check_message: str
    times: dict[str, float]
    explanation: dict[str, Any] | None = None
    """On NO: the steps (actions, observations) to a belief from which nothing wins, that
    belief as a list of states, and the text (``almostsure.explanation``)."""
    shrunk: Any = None
    """The post-processing of the extracted controller (``explicit.controller_shrink``:
    deterministic where the checker accepts it, else weighted; minimised), None where the
    extracted controller is output as it is (``raw_controller``, no check)."""
    check_stopped: str | None = None
    """The limit that stopped the independent check of a YES (the verdict stands)."""

    @property
    def verdict(self) -> bool:
        return bool(self.solution.verdict)

    @property
    def name(self) -> str:
        return self.loaded.name

    @property
    def method(self) -> str:
        return self.solution.method

    @property
    def reason(self) -> str:
        return self.solution.reason

    @property
    def stats(self) -> dict[str, Any]:
        return self.solution.stats

    @property
    def controller(self) -> Controller | None:
        """The output controller: the post-processed one where it was made, else the
        extracted one (None on NO)."""
        return self.shrunk.controller if self.shrunk is not None else self.solution.controller

    @property
    def controller_fields(self) -> dict[str, Any]:
        """The ``--json`` keys of the output controller (``controller_kind``,
        ``controller_output_nodes``, ``controller_sizes``, ``check_stopped``)."""
        return controller_fields(self.controller, self.shrunk, self.check_stopped)

    @property
    def certificate(self) -> Any:
        return self.solution.certificate

    @property
    def why(self) -> str:
        """What the verdict says of the objective as the user wrote it."""
        return verdict_reason(self.verdict, objective_text(self.loaded, self.request))

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` object of ``almostsure check``; its keys are documented in the
        README."""
        stats = self.stats
        info = self.loaded.info
        result = {
            "file": self.request.file,
            "model": self.name,
            "engine": self.engine,
            "method": self.method,
            "verdict": self.verdict,
            "why": self.why,
            "explanation": self.explanation,
            "states": info.get("states", stats["states"]),
            "sink": has_sink(self.loaded),
            "parity_states": stats["states"],
            "reduced_states": stats["reduced_states"],
            "supports": stats.get("supports"),
            "max_support": stats.get("max_support"),
            "product_states": stats.get("product_states"),
            "product_observations": stats.get("product_observations"),
            "controller_nodes": stats.get("controller_nodes"),
            "controller_checked": self.checked,
            **self.controller_fields,
            "time_s": round(self.times["total"], 6),
            "times_s": {phase: round(t, 6) for phase, t in self.times.items()},
            "peak_rss_mb": round(peak_resident_mb(), 1),
        }
        if self.engine == "symbolic":
            result.update({key: stats[key] for key in SYMBOLIC_KEYS})
            result.update({key: stats[key] for key in ("antichain", "antichain_given_up")
                           if key in stats})
        result.update(self.loaded.info)
        return result

    def output_texts(self, wanted: tuple[str, ...] = OUTPUT_OPTIONS) -> dict[str, str]:
        """The content of each output this result has, by option name (``controller``,
        ``dot``, ``certificate``, ``shield``), among ``wanted``."""
        texts = {}
        if self.controller is not None:
            if "controller" in wanted:
                texts["controller"] = controller_text(self.controller, self.name)
            if "dot" in wanted:
                texts["dot"] = controller_to_dot(self.controller, self.name)
        if "certificate" in wanted and self.certificate is not None:
            from almostsure.symbolic.certificate_data import to_plain
            data = to_plain(self.solution.model, self.certificate, self.name)
            texts["certificate"] = json.dumps(data, indent=1) + "\n"
        if "shield" in wanted and self.engine == "explicit" and \
                self.solution.product is not None:
            from almostsure.explicit.explain import shield
            text = json.dumps(shield(self.loaded.pomdp, self.solution.product,
                                     self.solution.region), indent=1)
            texts["shield"] = text + "\n"
        return texts

    def write(self, **paths: str) -> None:
        """Write outputs (``controller=``, ``dot=``, ``certificate=``, ``shield=`` paths) as
        one transaction: checked first, then all renamed into place together; an output this
        result does not have is removed rather than left from an earlier run."""
        unknown = sorted(set(paths) - set(OUTPUT_OPTIONS))
        if unknown:
            raise TypeError(f"unknown outputs {', '.join(unknown)}; expected "
                            f"{', '.join(OUTPUT_OPTIONS)}")
        outputs = OutputSet({f"--{k}": v for k, v in paths.items()}, {"the model": self.request.file})
        outputs.commit({f"--{k}": v for k, v in self.output_texts(tuple(paths)).items()})


SYMBOLIC_KEYS = ("layout", "bdd_backend", "bdd_vars", "bdd_peak_nodes", "bdd_final_nodes",
                 "iterations")
"""The symbolic engine's extra ``--json`` keys."""


class WitnessRejected(RuntimeError):
    """The independent checker rejected a witness: an internal error of an engine."""


def _load_model(request: Request) -> Loaded:
    """The model read state by state, with its objective (``loading.py``)."""
    from .loading import load_model
    return load_model(request)


def _load_symbolic(request: Request) -> SymbolicLoaded:
    """The PRISM program on BDDs, with its objective (``loading_symbolic.py``)."""
    from .loading_symbolic import load_symbolic
    return load_symbolic(request)


def _is_listed(loaded: Loaded | SymbolicLoaded) -> bool:
    """Was the model read state by state?"""
    from .loading import Loaded
    return isinstance(loaded, Loaded)


def _quiet(phase: str, stats: dict[str, Any]) -> None:
    """No progress display."""


def solve(request: Request, progress: Progress = _quiet) -> Result:
    """Load, solve and check ``request`` (see the module docstring); a YES whose witness
    the checker rejects raises :class:`WitnessRejected`."""
    with _model_text(request):
        return _solved(request, progress)


def _model_text(request: Request) -> contextlib.AbstractContextManager[None]:
    """Where the request gives its model as a string, reads of ``request.file`` get it."""
    if request.text is None:
        return contextlib.nullcontext()
    return given_texts({request.file: request.text})


def _solved(request: Request, progress: Progress) -> Result:
    start = time.perf_counter()
    progress("parse", {})
    choice = choose_engine(request)
    parse_time = time.perf_counter() - start
    solution, engine = _solve(choice, request, progress)
    loaded = choice.loaded
    t0 = time.perf_counter()
    shrunk, stopped = None, None
    try:
        checked, message, shrunk = _check_witness(loaded, solution, request, progress)
    except LimitReached as err:         # the verdict stands; the controller is unchecked
        checked, message, stopped = None, f"not checked: {err} during the check", str(err)
    times = {"parse": parse_time, **solution.times, "check": time.perf_counter() - t0}
    explained = None
    if not solution.verdict:
        progress("explain", solution.stats)
        t0 = time.perf_counter()
        explained = explanation(loaded, request)
        times["explain"] = time.perf_counter() - t0
    times["total"] = time.perf_counter() - start
    return Result(request=request, loaded=loaded, solution=solution, engine=engine,
                  checked=checked, check_message=message, times=times, explanation=explained,
                  shrunk=shrunk, check_stopped=stopped)


def check(file: str, *, timeout: float | None = None, max_memory: float | None = None,
          progress: Progress = _quiet, **options: Any) -> Result:
    """:func:`solve` on ``Request(file=file, **options)`` under optional limits (seconds,
    MB; :class:`LimitReached` when one is reached). ``prop`` may be one property text."""
    if isinstance(options.get("prop"), str):
        options["prop"] = (options["prop"],)
    if isinstance(options.get("const"), str):
        options["const"] = (options["const"],)
    request = Request(file=str(file), **options)
    with limits(timeout, max_memory, request.max_nodes):
        return solve(request, progress)


@contextmanager
def limits(timeout: float | None, max_memory: float | None,
            max_nodes: int | None) -> Iterator[None]:
    from almostsure.symbolic.backend import counting_nodes
    with counting_nodes(max_memory) as nodes, \
            Limits(timeout, max_memory, max_nodes, nodes.live_nodes):
        yield


@dataclass(frozen=True)
class Choice:
    """The engine to run on the loaded model: ``layout`` for the symbolic engine, and
    ``fallback`` when a time budget applies after which the explicit engine answers."""

    loaded: Loaded | SymbolicLoaded
    engine: str
    layout: str | None = None
    fallback: bool = False


def choose_engine(request: Request) -> Choice:
    """The loaded model and the engine (and layout) to run on it.

    ``auto``: a PRISM program is encoded on BDDs and ``symbolic.solver.choose_layout``
    decides; where it picks the antichain layout the symbolic engine runs it (with a time
    budget), otherwise the explicit engine reads the model state by state.  ``symbolic`` on
    another format compiles the explicit model (layout hybrid unless given).
    """
    prism = format_of(request.file) == "prism"
    if request.engine == "symbolic":
        return Choice(_load_symbolic(request) if prism else _load_model(request), "symbolic",
                      request.layout)
    if request.engine == "auto" and prism:
        from almostsure.symbolic import solver as symbolic_solver
        from almostsure.symbolic.budget import OverBudget, within
        from almostsure.symbolic.backend import without_frames
        from almostsure.symbolic.expressions import BeyondSymbolic
        try:
            with within(PROBE_BUDGET_S):
                loaded = _load_symbolic(request)
                layout = symbolic_solver.choose_layout(loaded.pomdp, request.method)
        except (OverBudget, BeyondSymbolic) as err:
            # a deep symbolic fixpoint, or a model beyond the symbolic builder (too many
            # values of one expression, too deep a nesting): the explicit engine reads it
            without_frames(err)
            layout = None
        if layout == "antichain":
            return Choice(loaded, "symbolic", "antichain", fallback=True)
    return Choice(_load_model(request), "explicit")


def _solve(choice: Choice, request: Request, progress: Progress) -> tuple[Any, str]:
    """Run the chosen engine; returns the solution and the engine that produced it."""
    from almostsure.explicit.solver import solve as explicit_solve
    loaded, layout = choice.loaded, choice.layout
    if choice.engine == "explicit":
        return explicit_solve(loaded.pomdp, method=request.method, progress=progress,
                              max_states=request.max_states), "explicit"
    from almostsure.symbolic import solver as symbolic_solver
    from almostsure.symbolic.antichain import OverBudget

    def watched(phase: str, stats: dict[str, Any]) -> None:
        """The display, and --max-nodes at every phase (the watchdog covers the phases)."""
        progress(phase, stats)
        if request.max_nodes is not None and stats.get("bdd_nodes", 0) > request.max_nodes:
            raise LimitReached(f"limit of {request.max_nodes} BDD nodes reached "
                               f"({stats['bdd_nodes']} live)")

    if _is_listed(loaded):
        chosen = layout if layout not in (None, "auto") else "hybrid"
        return symbolic_solver.solve_symbolic(loaded.pomdp, layout=chosen,
                                              method=request.method,
                                              reordering=request.reorder,
                                              progress=watched), "symbolic"
    m = loaded.pomdp
    if not choice.fallback:
        return symbolic_solver.solve_pomdp(m, layout or "auto", request.method,
                                           progress=watched), "symbolic"
    try:                           # auto chose the antichain layout
        return symbolic_solver.solve_pomdp(m, "antichain", request.method, progress=watched,
                                           budget_s=symbolic_solver.antichain_budget(m)), \
            "symbolic"
    except OverBudget:             # the explicit engine instead
        return explicit_solve(_load_model(request).pomdp, method=request.method,
                              progress=progress, max_states=request.max_states), "explicit"


def _check_witness(loaded: Loaded | SymbolicLoaded, solution: Solution, request: Request,
                   progress: Progress) -> tuple[bool | None, str, Any]:
    """Run the independent checker on a YES witness (unless ``request.check`` is off): the
    certificate, then the listed controller, post-processed (``explicit.controller_shrink``,
    each candidate checked) unless ``request.raw_controller``; a model on BDDs is built
    state by state for the controller check.  Returns (checked, message, shrunk)."""
    if not solution.verdict or not request.check:
        return None, "not checked (--no-check)", None
    progress("check", solution.stats)
    certificate = solution.certificate
    messages = []
    if certificate is not None:
        from almostsure.symbolic.certificate import check_certificate
        verdict = check_certificate(solution.model, certificate)
        if not verdict.ok:
            raise WitnessRejected("the certificate checker rejected the certificate: "
                                  f"{verdict.message}")
        messages.append(verdict.message)
        if solution.controller is None or solution.stats["states"] > CHECK_LISTED_STATES:
            return True, messages[0], None
    from almostsure.explicit.check import check_controller
    g = loaded.pomdp if _is_listed(loaded) else _load_model(request).pomdp
    shrunk = None
    if request.raw_controller:
        result = check_controller(g, solution.controller)
    else:
        from almostsure.explicit.controller_shrink import shrink
        progress("check", dict(solution.stats, shrinking=solution.controller.num_nodes))
        shrunk = shrink(g, solution.controller, check_controller)
        result = shrunk.check
    if not result.ok:
        raise WitnessRejected("the independent checker rejected the controller:\n"
                              + result.explain())
    return True, "; ".join([*messages, result.message]), shrunk


# -- controllers and certificates given by the user --------------------------------------

@dataclass(frozen=True)
class Verification:
    """The answer of ``verify``: accepted or not, and the checker's explanation."""

    ok: bool
    message: str


def certificate_data(path: str) -> dict[str, Any] | None:
    """The content of ``path`` if it is a certificate file; None otherwise (a controller
    file, or one whose mistakes the controller reader reports, after the model is read)."""
    from almostsure.symbolic.certificate_data import FORMAT
    if path == "-":
        return None
    try:
        data = read_json_object(path)
    except InputError:
        return None
    return data if isinstance(data, dict) and data.get("format") == FORMAT else None


def read_certificate(request: Request, path: str, data: Mapping[str, Any]) -> tuple[Any, Any]:
    """The model on BDDs, as the antichain layout solved it (a PRISM program encoded
    directly, any other input compiled), and the certificate ``data`` describes for it."""
    from almostsure.symbolic import solver as symbolic_solver
    from almostsure.symbolic.certificate_data import DataError, from_plain
    from almostsure.symbolic.cobuchi import normalised
    from almostsure.symbolic.compile import compile_explicit
    if format_of(request.file) == "prism":
        m = _load_symbolic(request).pomdp
    else:
        m = compile_explicit(_load_model(request).pomdp)
    m = normalised(m)
    if symbolic_solver.fast_path(m) is None:
        raise InputError("the model's objective is not a reachability or Buchi objective, "
                         "which a certificate is for", request.file)
    try:
        return m, from_plain(m, data)
    except DataError as err:
        raise InputError(f"not a certificate of this model: {err}", path) from None


def verify(request: Request, witness: str) -> Verification:
    """Check a controller file or a certificate file ``witness`` against the model."""
    with _model_text(request):
        return _verified(request, witness)


def _verified(request: Request, witness: str) -> Verification:
    data = certificate_data(witness)
    if data is not None:
        from almostsure.symbolic.certificate import check_certificate
        result = check_certificate(*read_certificate(request, witness, data))
        return Verification(result.ok, f"{'ACCEPTED' if result.ok else 'REJECTED'}: "
                                       f"{result.message}")
    from almostsure.explicit.check import check_controller
    loaded = _load_model(request)
    result = check_controller(loaded.pomdp, read_controller(witness, loaded.pomdp))
    return Verification(result.ok, result.explain())


@dataclass(frozen=True)
class Simulation:
    """A simulation set-up: the model read state by state, the controller (listed, or the
    support-memory controller of a certificate) and the model's probabilities."""

    loaded: Loaded
    controller: Any

    def traces(self, steps: int, seed: int = 0) -> Iterator[Any]:
        """Runs of ``steps`` steps, one after the other, from one seeded generator."""
        from almostsure.explicit.simulate import simulate as run
        rng = random.Random(seed)
        while True:
            yield run(self.loaded.pomdp, self.controller, steps, rng,
                      self.loaded.probabilities)

    def reach_times(self, runs: int, steps: int, seed: int = 0) -> list[int | None]:
        """For each of ``runs`` runs, the first step at which it is in the target (None if
        it never is); reachability objectives only."""
        from almostsure.explicit.simulate import reach_time
        traces = self.traces(steps, seed)
        return [reach_time(next(traces), self.loaded.reach_target) for _ in range(runs)]

    def witnesses(self, runs: int, steps: int, seed: int = 0) -> int:
        """How many of ``runs`` runs show the objective's finite-horizon witness (the
        target reached; or an even minimum priority over the second half)."""
        from almostsure.explicit.simulate import witnessed
        traces = self.traces(steps, seed)
        return sum(witnessed(next(traces), steps, self.loaded.reach_target)
                   for _ in range(runs))


def simulation(request: Request, witness: str) -> Simulation:
    """The model of ``request`` under the controller or certificate file ``witness``."""
    with _model_text(request):
        return _simulation(request, witness)


def _simulation(request: Request, witness: str) -> Simulation:
    data = certificate_data(witness)
    loaded = _load_model(request)
    if data is not None:
        from almostsure.symbolic.support_controller import LazyController
        controller = LazyController(*read_certificate(request, witness, data))
    else:
        controller = read_controller(witness, loaded.pomdp)
    return Simulation(loaded, controller)
