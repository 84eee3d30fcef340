"""The ``almostsure`` command line.

* ``almostsure check MODEL``: decide whether a finite-memory controller wins the objective
  almost surely; every YES controller is checked independently before it is printed.
* ``almostsure verify MODEL CONTROLLER.json``: run the independent checker on any controller.
* ``almostsure simulate MODEL CONTROLLER.json``: run the model under a controller.

Exit status (``exits.py``): 0 winning (or controller accepted), 1 not winning (or rejected),
2 bad input or usage, 3 stopped by a limit, 4 internal error (such as a controller the checker
rejects), 130 / 143 interrupted by Ctrl-C / SIGTERM.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path
from collections.abc import Sequence
from typing import Any

from almostsure.explicit.check import check_controller
from almostsure.explicit.explain import explain_no, shield
from almostsure.explicit.simulate import simulate, witnessed
from almostsure.explicit.methods import METHODS, NotApplicable
from almostsure.explicit.solver import Solution, solve
from almostsure.symbolic import solver as symbolic_solver
from almostsure.symbolic.backend import counting_nodes
from almostsure.symbolic.certificate import Certificate, check_certificate
from almostsure.symbolic.certificate_data import FORMAT as CERTIFICATE_FORMAT, DataError, from_plain, to_plain
from almostsure.symbolic.cobuchi import normalised
from almostsure.symbolic.compile import SymbolicPomdp, compile_explicit
from almostsure.symbolic.explain import explain_no as symbolic_explain
from almostsure.symbolic.antichain import OverBudget
from almostsure.symbolic.solver import LAYOUTS
from almostsure.symbolic.support_controller import LazyController

from .batch import check_each, properties_to_check
from almostsure.frontend.controller_dot import controller_to_dot
from almostsure.frontend.controller_json import controller_text, read_controller, read_json_object
from almostsure.frontend.errors import InputError
from almostsure.frontend.exits import (EXIT_ERROR, EXIT_INTERNAL, EXIT_LIMIT, EXIT_NOT_WINNING, EXIT_WINNING,
                    run_command)
from almostsure.frontend.limits import (LimitReached, Limits, StateLimitReached, add_limit_arguments,
                     peak_resident_mb, positive_integer)
from almostsure.frontend.outputs import OutputSet, command_files
from .loading import PRISM_SUFFIXES, Loaded, add_model_arguments, load_model
from .loading_symbolic import SymbolicLoaded, load_symbolic
from .progress import ProgressDisplay
from almostsure.frontend.report import (explanation_lines, method_line, objective_words, sizes_line,
                     verdict_reason)
from almostsure.frontend.automata.hoa import write_hoa
from almostsure.frontend.ltl.translate import translate
from almostsure.frontend.props import parse_ltl, show
from almostsure.frontend.spot_backend import spot_translate

__all__ = ["EXIT_ERROR", "EXIT_INTERNAL", "EXIT_LIMIT", "EXIT_NOT_WINNING", "EXIT_WINNING",
           "main"]
ENGINES = ("explicit", "symbolic", "auto")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="almostsure",
        description="Almost-sure objectives in POMDPs under finite-memory controllers.")
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="decide a model and print the verdict and a controller",
                           description="Decide whether a finite-memory controller wins the "
                                       "objective with probability 1.")
    add_model_arguments(check)
    check.add_argument("props_file", nargs="?", metavar="FILE.props",
                       help="a properties file (as --props; PRISM's 'prism MODEL PROPS')")
    check.add_argument("--method", choices=METHODS, default="auto",
                       help="auto (default): fast path for reachability/Buchi objectives when "
                            "it applies; general: always the full pipeline; reach, buchi: force "
                            "that fast path")
    check.add_argument("--engine", choices=ENGINES, default="explicit",
                       help="explicit (default): supports as bitmasks, state by state; "
                            "symbolic: BDDs (see --layout); auto: the symbolic antichain "
                            "layout where its rule chooses it (a PRISM program with a "
                            "reachability or Buchi objective and large observation classes), "
                            "the explicit engine otherwise")
    check.add_argument("--layout", choices=LAYOUTS,
                       help="symbolic engine: how belief supports are kept (by default "
                            "antichain or sets for reachability and Buchi objectives, by the "
                            "size of the observation classes, hybrid otherwise; hybrid: "
                            "numbered supports, guesses as bits; full: one bit per "
                            "position of an observation class; sets: each support a BDD over "
                            "the model's states, for reachability and Buchi objectives; "
                            "antichain: supports never listed, maximal winning supports only, "
                            "for reachability and Buchi objectives)")
    check.add_argument("--reorder", action="store_true",
                       help="symbolic engine: let CUDD reorder variables dynamically")
    check.add_argument("--max-nodes", type=positive_integer, metavar="N",
                       help="symbolic engine: stop cleanly when more than N BDD nodes are live")
    check.add_argument("--controller", metavar="OUT.json",
                       help="write the witness controller (JSON) when the answer is YES")
    check.add_argument("--dot", metavar="OUT.dot", help="write the controller as Graphviz DOT")
    check.add_argument("--certificate", metavar="OUT.json",
                       help="antichain layout: write the certificate (winning supports, "
                            "allowed actions, ranked blocks) when the answer is YES; "
                            "`almostsure verify MODEL OUT.json` checks it")
    check.add_argument("--shield", metavar="OUT.json",
                       help="write the winning region as a shield: the actions that keep the "
                            "almost-sure guarantee at every winning belief")
    check.add_argument("--json", action="store_true",
                       help="print one JSON result object on stdout instead of text")
    check.add_argument("--no-check", action="store_true",
                       help="do not run the independent checker on the controller "
                            "(for benchmarking)")
    check.add_argument("--quiet", action="store_true", help="no progress display on stderr")
    add_limit_arguments(check)
    verify = sub.add_parser("verify", help="check a controller against a model",
                            description="Run the independent checker: the product Markov "
                                        "chain of the model and the controller, whose bottom "
                                        "SCCs must all have an even minimum priority.")
    add_model_arguments(verify)
    verify.add_argument("controller_file", metavar="CONTROLLER.json")
    add_limit_arguments(verify)
    sim = sub.add_parser("simulate", help="run the model under a controller",
                         description="Simulate the model under a controller, with the model's "
                                     "probabilities (uniform over successors for PPS files).")
    add_model_arguments(sim)
    sim.add_argument("controller_file", metavar="CONTROLLER.json")
    sim.add_argument("--steps", type=positive_integer, default=20,
                     help="steps per run (default 20)")
    sim.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    sim.add_argument("--runs", type=positive_integer, default=1,
                     help="number of runs; with more than one, print the fraction of runs "
                          "that show the objective's finite-horizon witness")
    add_limit_arguments(sim)
    tr = sub.add_parser("translate", help="translate LTL to a deterministic parity automaton",
                        description="Print the min-even deterministic parity automaton of an "
                                    "LTL formula in HOA format (like Spot's ltl2tgba -D -P -H).")
    tr.add_argument("formula", help="LTL formula, e.g. 'G F \"a\" & G F \"c\"'")
    tr.add_argument("--ltl-backend", choices=("own", "spot"), default="own",
                    help="our own translator (default) or Spot")
    tr.add_argument("--stats", action="store_true",
                    help="print the formula as read and the automaton's size and priorities "
                         "instead of the automaton")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    command = {"check": _check, "verify": _verify, "simulate": _simulate,
               "translate": _translate}[args.command]
    return run_command(command, args, (InputError, NotApplicable))


def _check(args: argparse.Namespace) -> int:
    outputs = command_files(args)          # bad paths are refused before anything is read
    runs = properties_to_check(args)
    if runs is not None:
        return check_each(runs, _check, args.json, (InputError, NotApplicable))
    start = time.perf_counter()
    _check_engine_options(args)
    display = ProgressDisplay(enabled=not args.quiet and not args.json)
    try:
        with counting_nodes(args.max_memory) as nodes, \
                Limits(args.timeout, args.max_memory, args.max_nodes, nodes.live_nodes), display:
            display.update("parse", {})
            loaded = _load(args)
            parse_time = time.perf_counter() - start
            solution = _solve(loaded, args, display)
            checked, check_message, check_time = _check_witness(loaded, solution, args, display)
            t0 = time.perf_counter()
            explanation = _explanation(loaded, args, solution, display)
            explain_time = time.perf_counter() - t0
    except LimitReached as err:
        outputs.commit({})                  # no earlier run's file passes for this run's
        print(f"almostsure: stopped: {err} during {display.phase}; statistics so far: "
              f"{_one_line(display.stats)}", file=sys.stderr)
        return EXIT_LIMIT
    if checked is False:
        return EXIT_INTERNAL
    times = {"parse": parse_time, **solution.times, "check": check_time}
    if not solution.verdict:
        times["explain"] = explain_time
    times["total"] = time.perf_counter() - start
    _write_outputs(args, loaded, solution, outputs)
    if args.json:
        print(json.dumps(result_object(loaded, args, solution, checked, times, explanation),
                         indent=1))
    else:
        print(_report(loaded, args.file, solution, check_message, times, args, explanation))
    return EXIT_WINNING if solution.verdict else EXIT_NOT_WINNING


def _check_engine_options(args: argparse.Namespace) -> None:
    """Refuse options that the chosen engine does not have."""
    if args.engine != "symbolic":
        given = [f"--{name.replace('_', '-')}" for name in ("layout", "max_nodes")
                 if getattr(args, name) is not None] + (["--reorder"] if args.reorder else [])
        if given:
            raise InputError(f"{', '.join(given)} apply to --engine symbolic only", args.file)
    elif args.shield:
        raise InputError("--shield is read off the explicit engine's product: use --engine "
                         "explicit", args.file)


def _load(args: argparse.Namespace) -> Loaded | SymbolicLoaded:
    """The model with its objective: a PRISM program goes straight to BDDs for the symbolic
    engine; every other input (and every input of the explicit engine) is read state by
    state."""
    if args.engine in ("symbolic", "auto") and Path(args.file).suffix.lower() in PRISM_SUFFIXES:
        loaded = load_symbolic(args)
        if args.engine == "symbolic":
            return loaded
        args.chosen_layout = symbolic_solver.choose_layout(loaded.pomdp, args.method)
        if args.chosen_layout == "antichain":
            args.engine = "symbolic"
            return loaded
    if args.engine == "auto":
        args.engine = "explicit"    # the antichain layout does not pay here
    return load_model(args)


def _solve(loaded: Loaded | SymbolicLoaded, args: argparse.Namespace,
           display: ProgressDisplay) -> Solution:
    """Run the chosen engine on the loaded POMDP; the symbolic engine's default layout is
    ``symbolic.solver.choose_layout``'s (symbolic/README.md gives the measurements)."""
    if args.engine == "explicit":
        return solve(loaded.pomdp, method=args.method, progress=display.update,
                     max_states=args.max_states)

    def progress(phase: str, stats: dict[str, Any]) -> None:
        """The display, and --max-nodes at every phase (the watchdog covers the phases)."""
        display.update(phase, stats)
        if args.max_nodes is not None and stats.get("bdd_nodes", 0) > args.max_nodes:
            raise LimitReached(f"limit of {args.max_nodes} BDD nodes reached "
                               f"({stats['bdd_nodes']} live)")

    if isinstance(loaded, Loaded):
        layout = args.layout if args.layout not in (None, "auto") else "hybrid"
        return symbolic_solver.solve_symbolic(loaded.pomdp, layout=layout,
                                              method=args.method, reordering=args.reorder,
                                              progress=progress)
    m = loaded.pomdp
    if getattr(args, "chosen_layout", None) is None:
        return symbolic_solver.solve_pomdp(m, args.layout or "auto", args.method,
                                           progress=progress)
    try:                           # --engine auto chose the antichain layout
        return symbolic_solver.solve_pomdp(m, "antichain", args.method, progress=progress,
                                           budget_s=symbolic_solver.antichain_budget(m))
    except OverBudget:
        args.engine = "explicit"   # the explicit engine instead
        return solve(load_model(args).pomdp, method=args.method, progress=display.update,
                     max_states=args.max_states)


def _check_witness(loaded: Loaded | SymbolicLoaded, solution: Solution,
                   args: argparse.Namespace,
                   display: ProgressDisplay) -> tuple[bool | None, str, float]:
    """Run the independent checker on a YES controller (unless --no-check); a model on BDDs
    is built state by state for it (``--max-states`` bounds that build)."""
    if not solution.verdict or args.no_check:
        return None, "not checked (--no-check)", 0.0
    display.update("check", solution.stats)
    t0 = time.perf_counter()
    certificate = getattr(solution, "certificate", None)
    messages = []
    if certificate is not None:
        verdict = check_certificate(solution.model, certificate)
        if not verdict.ok:
            print("almostsure: internal error: the certificate checker rejected the "
                  f"certificate: {verdict.message}", file=sys.stderr)
            return False, verdict.message, time.perf_counter() - t0
        messages.append(verdict.message)
        if solution.controller is None or solution.stats["states"] > CHECK_LISTED_STATES:
            return True, messages[0], time.perf_counter() - t0
    g = loaded.pomdp if isinstance(loaded, Loaded) else load_model(args).pomdp
    result = check_controller(g, solution.controller)
    if not result.ok:
        print("almostsure: internal error: the independent checker rejected the "
              "controller:\n" + result.explain(), file=sys.stderr)
    return result.ok, "; ".join([*messages, result.message]), time.perf_counter() - t0


EXPLAIN_STATES = 100_000
"""The BDD engine's NO is explained on the model built state by state (as the explicit
engine explains it) up to this many states (and ``--max-states``), on BDDs beyond."""


def _explanation(loaded: Loaded | SymbolicLoaded, args: argparse.Namespace,
                 solution: Solution, display: ProgressDisplay) -> dict[str, Any] | None:
    """The explanation of a NO (``explicit.explain.explain_no`` on the parity POMDP state by
    state; for a model on BDDs of more than EXPLAIN_STATES states,
    ``symbolic.explain.explain_no``); None on YES."""
    if solution.verdict:
        return None
    display.update("explain", solution.stats)
    product = "automaton_states" in loaded.info
    if not isinstance(loaded, Loaded):
        m = loaded.pomdp
        bound = min(args.max_states or EXPLAIN_STATES, EXPLAIN_STATES)
        try:
            if m.enc.bdd.count(m.states, nvars=len(m.enc.vars(m.state))) > bound:
                raise StateLimitReached("explained on BDDs")
            loaded = load_model(argparse.Namespace(**dict(vars(args), max_states=bound)))
        except StateLimitReached:
            return symbolic_explain(m, _objective_text(loaded, args),
                                    _model_state if product else str)
    g = loaded.pomdp
    names = [_model_state(name) for name in g.states] if product else None
    return explain_no(g, _objective_text(loaded, args), sink_index(loaded), names)


def _model_state(name: str) -> str:
    """The model's state of a product state named ``s | q``."""
    return name.split(" | ", 1)[0]


def _objective_text(loaded: Loaded | SymbolicLoaded, args: argparse.Namespace) -> str:
    """The objective as the user wrote it: the ``--ltl`` text, else
    ``frontend.report.objective_words``."""
    if args.ltl is not None:
        return " ".join(args.ltl.split())
    return objective_words(loaded.describe)


def sink_index(loaded: Loaded) -> int | None:
    """The losing sink that ``with_priorities`` added for disabled actions, if any (the last
    state of the parity POMDP)."""
    model = loaded.model
    if model is None or loaded.pomdp.num_states == model.num_states:
        return None
    return model.num_states


def has_sink(loaded: Loaded | SymbolicLoaded) -> bool:
    """Did the objective add the losing sink (either engine)?"""
    if isinstance(loaded, Loaded):
        return sink_index(loaded) is not None
    return "sink" in loaded.pomdp.state


CHECK_LISTED_STATES = 100_000
"""With a certificate, the listed controller is also given to the product-chain checker
(which builds the model state by state) up to this many model states."""


def _write_outputs(args: argparse.Namespace, loaded: Loaded, solution: Solution,
                   outputs: OutputSet) -> None:
    """Put the outputs this run produced in place together (the others are removed)."""
    name, texts = loaded.name, {}
    if solution.controller is not None:
        if args.controller:
            texts["--controller"] = controller_text(solution.controller, name)
        if args.dot:
            texts["--dot"] = controller_to_dot(solution.controller, name)
    certificate = getattr(solution, "certificate", None)
    if args.certificate and certificate is not None:
        data = to_plain(solution.model, certificate, name)
        texts["--certificate"] = json.dumps(data, indent=1) + "\n"
    if args.shield and getattr(solution, "product", None) is not None:
        text = json.dumps(shield(loaded.pomdp, solution.product, solution.region), indent=1)
        texts["--shield"] = text + "\n"
    outputs.commit(texts)


def _one_line(stats: dict[str, int]) -> str:
    return ", ".join(f"{key} {value}" for key, value in stats.items()) or "none"


SYMBOLIC_KEYS = ("layout", "bdd_backend", "bdd_vars", "bdd_peak_nodes", "bdd_final_nodes",
                 "iterations")
"""The symbolic engine's extra ``--json`` keys."""


def result_object(loaded: Loaded, args: argparse.Namespace, solution: Solution,
                  checked: bool | None, times: dict[str, float],
                  explanation: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``--json`` object; its keys are documented in the README."""
    stats = solution.stats
    result = {
        "file": args.file,
        "model": loaded.name,
        "engine": args.engine,
        "method": solution.method,
        "verdict": solution.verdict,
        "why": verdict_reason(solution.verdict, _objective_text(loaded, args)),
        "explanation": explanation,
        "states": loaded.info.get("states", stats["states"]),
        "sink": has_sink(loaded),
        "parity_states": stats["states"],
        "reduced_states": stats["reduced_states"],
        "supports": stats.get("supports"),
        "max_support": stats.get("max_support"),
        "product_states": stats.get("product_states"),
        "product_observations": stats.get("product_observations"),
        "controller_nodes": stats.get("controller_nodes"),
        "controller_checked": checked,
        "time_s": round(times["total"], 6),
        "times_s": {phase: round(t, 6) for phase, t in times.items()},
        "peak_rss_mb": round(peak_resident_mb(), 1),
    }
    if args.engine == "symbolic":
        result.update({key: stats[key] for key in SYMBOLIC_KEYS})
        for key in ("antichain", "antichain_given_up"):
            if key in stats:
                result[key] = stats[key]
    result.update(loaded.info)
    return result


def _report(loaded: Loaded, file: str, solution: Solution, check_message: str,
            times: dict[str, float], args: argparse.Namespace,
            explanation: dict[str, Any] | None = None) -> str:
    stats = solution.stats
    verdict = ("YES: a finite-memory controller wins almost surely" if solution.verdict
               else "NO: no finite-memory controller wins almost surely")
    info = dict(loaded.info, sink=has_sink(loaded))
    info.setdefault("states", stats["states"])
    lines = [f"model:      {loaded.name or file} ({file})"]
    lines += [f"{key + ':':11} {value}" for key, value in loaded.describe]
    lines += [f"verdict:    {verdict}",
              f"why:        {verdict_reason(solution.verdict, _objective_text(loaded, args))}",
              f"method:     {method_line(solution.method, solution.reason)}",
              f"sizes:      {sizes_line(info, stats)}"]
    if args.engine == "symbolic":
        lines.append(f"bdd:        {stats['layout']} layout on {stats['bdd_backend']}, "
                     f"{stats['bdd_vars']} variables, peak {stats['bdd_peak_nodes']} live "
                     f"nodes, {stats['bdd_final_nodes']} at the end")
    if solution.controller is not None:
        written = [f"written to {path}" for path in (args.controller, args.dot) if path]
        lines.append(f"controller: {solution.controller.num_nodes} nodes"
                     f"{', ' + ', '.join(written) if written else ''}; {check_message}")
    elif getattr(solution, "certificate", None) is not None:
        lines.append(f"controller: belief-support memory (more than {symbolic_solver.LISTED_LIMIT} supports "
                     f"reachable, not listed); {check_message}")
    if getattr(solution, "certificate", None) is not None and args.certificate:
        lines.append(f"certificate: written to {args.certificate}")
    lines += [f"why not:    {line}" for line in explanation_lines(explanation)]
    lines.append("time:       " + ", ".join(f"{phase} {t:.3f}s" for phase, t in times.items()))
    return "\n".join(lines)


def _verify(args: argparse.Namespace) -> int:
    command_files(args)
    with Limits(args.timeout, args.max_memory):
        data = _certificate_data(args.controller_file)
        if data is not None:
            return _verify_certificate(args, data)
        loaded = load_model(args)
        controller = read_controller(args.controller_file, loaded.pomdp)
        result = check_controller(loaded.pomdp, controller)
    print(result.explain())
    return EXIT_WINNING if result.ok else EXIT_NOT_WINNING


def _certificate_data(path: str) -> dict[str, Any] | None:
    """The content of ``path`` if it is a certificate file; None otherwise (a controller
    file, or one whose mistakes the controller reader reports, after the model is read)."""
    if path == "-":
        return None
    try:
        data = read_json_object(path)
    except InputError:
        return None
    return data if isinstance(data, dict) and data.get("format") == CERTIFICATE_FORMAT else None


def _read_certificate(args: argparse.Namespace, data: dict[str, Any]
                      ) -> tuple[SymbolicPomdp, Certificate]:
    """The model on BDDs, as the antichain layout solved it (a PRISM program encoded
    directly, any other input compiled), and the certificate ``data`` describes for it."""
    if Path(args.file).suffix.lower() in PRISM_SUFFIXES:
        m = load_symbolic(args).pomdp
    else:
        m = compile_explicit(load_model(args).pomdp)
    m = normalised(m)
    if symbolic_solver.fast_path(m) is None:
        raise InputError("the model's objective is not a reachability or Buchi objective, "
                         "which a certificate is for", args.file)
    try:
        return m, from_plain(m, data)
    except DataError as err:
        raise InputError(f"not a certificate of this model: {err}",
                         args.controller_file) from None


def _verify_certificate(args: argparse.Namespace, data: dict[str, Any]) -> int:
    """Check a certificate file against the model."""
    m, certificate = _read_certificate(args, data)
    result = check_certificate(m, certificate)
    print(f"{'ACCEPTED' if result.ok else 'REJECTED'}: {result.message}")
    return EXIT_WINNING if result.ok else EXIT_NOT_WINNING


def _simulate(args: argparse.Namespace) -> int:
    """One trace, printed as it runs, or the count of witnesses over ``--runs`` traces (no
    trace is kept whole)."""
    command_files(args)
    with Limits(args.timeout, args.max_memory):
        data = _certificate_data(args.controller_file)
        loaded = load_model(args)
        g = loaded.pomdp
        if data is not None:
            controller = LazyController(*_read_certificate(args, data))
        else:
            controller = read_controller(args.controller_file, g)
        rng = random.Random(args.seed)
        traces = (simulate(g, controller, args.steps, rng, loaded.probabilities)
                  for _ in range(args.runs))
        try:
            if args.runs == 1:
                print("time | state | observation | node | action | support size | priority")
                for step in next(traces):
                    print(f"{step.time} | {g.states[step.state]} | "
                          f"{g.observations[step.observation]} | {step.node} | "
                          f"{step.action or '-'} | {step.support_size} | {step.priority}")
                return EXIT_WINNING
            witnesses = sum(witnessed(trace, args.steps, loaded.reach_target)
                            for trace in traces)
        except ValueError as err:
            raise InputError(str(err), args.controller_file) from None
    what = "reached the target" if loaded.reach_target is not None else \
        "had an even minimum priority over the second half"
    print(f"{witnesses} of {args.runs} runs {what} ({witnesses / args.runs:.3f})")
    return EXIT_WINNING


def _translate(args: argparse.Namespace) -> int:
    formula = parse_ltl(args.formula)
    start = time.perf_counter()
    automaton = (spot_translate(formula) if args.ltl_backend == "spot" else translate(formula))
    seconds = time.perf_counter() - start
    if args.stats:
        print(f"formula:    {show(formula)}")
        print(f"atoms:      {', '.join(automaton.aps) or 'none'}")
        print(f"automaton:  {automaton.num_states} states, priorities "
              f"{sorted(automaton.priorities())} (min-even, transition-based)")
        print(f"time:       {seconds:.3f}s")
    else:
        print(write_hoa(automaton, show(formula)), end="")
    return EXIT_WINNING


if __name__ == "__main__":
    sys.exit(main())
