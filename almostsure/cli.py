"""The ``almostsure`` command line.

* ``almostsure check MODEL``: decide whether a finite-memory controller wins the objective
  almost surely; every YES controller is checked independently before it is printed.
* ``almostsure verify MODEL CONTROLLER.json``: run the independent checker on any controller.
* ``almostsure simulate MODEL CONTROLLER.json``: run the model under a controller.
* ``almostsure show-controller CONTROLLER.json``: print a controller file compactly.

The output controller of ``check`` is the extracted one post-processed by
``explicit/controller_shrink.py`` (deterministic if the checker accepts it, else weighted;
minimised), unless ``--raw-controller`` or ``--no-check``.

Exit status (``exits.py``): 0 winning (or controller accepted), 1 not winning (or rejected),
2 bad input or usage, 3 stopped by a limit, 4 internal error (such as a controller the checker
rejects), 5 a controller found but its check stopped by a limit, 130 / 143 interrupted by
Ctrl-C / SIGTERM.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import json
import sys
import time
from collections.abc import Sequence

from almostsure.frontend.errors import InputError
from almostsure.frontend.exits import (EXIT_ERROR, EXIT_INTERNAL, EXIT_LIMIT, EXIT_NOT_WINNING,
                                       EXIT_UNCHECKED, EXIT_WINNING, add_debug_argument,
                                       run_command)
from almostsure.frontend.output_controller import (add_show_controller, controller_summary,
                                                   show_controller_command)
from almostsure.frontend.limits import LimitReached, Limits, add_limit_arguments, positive_integer
from almostsure.frontend.methods import METHODS, NotApplicable
from almostsure.frontend.outputs import OUTPUT_OPTIONS, command_files
from almostsure.frontend.report import explanation_lines, method_line, sizes_line
from almostsure.symbolic.layouts import LAYOUTS, LISTED_LIMIT

from . import __version__
from .api import ENGINES, Result, WitnessRejected, limits, request_of, simulation, solve, verify
from .batch import check_each, properties_to_check
from .explanation import has_sink
from .progress import ProgressDisplay

__all__ = ["EXIT_ERROR", "EXIT_INTERNAL", "EXIT_LIMIT", "EXIT_NOT_WINNING", "EXIT_WINNING",
           "main"]


def add_model_arguments(parser: argparse.ArgumentParser) -> None:
    """The model file argument and the options that say how to read it and what to check."""
    parser.add_argument("file", help="model file: PRISM language (.prism, .nm, .pm), Cassandra "
                                     "(.pomdp), Storm's DRN (.drn), or the PPS format of the "
                                     "ICRA 2015 tool")
    group = parser.add_argument_group("model and objective")
    group.add_argument("--const", "-const", "--constants", action="append", default=[],
                       metavar="N=4,M=2", help="values of the model's undefined constants "
                                               "(-const as in PRISM, --constants as in Storm)")
    group.add_argument("--prop", metavar="PROPERTY", action="append",
                       help="the property, e.g. 'Pmax=? [\"notbad\" U \"goal\"]' (check: "
                            "repeat it to check several)")
    group.add_argument("--props", metavar="FILE.props", help="a PRISM properties file")
    group.add_argument("--property", metavar="NAME_OR_INDEX",
                       help="which property of --props (its name, or its 1-based index; "
                            "default: the only one)")
    group.add_argument("--ltl", metavar="FORMULA",
                       help="LTL objective, e.g. 'G F \"a\" & G F \"c\"' (atoms: quoted "
                            "labels, or Boolean expressions over variables)")
    group.add_argument("--ltl-backend", choices=("own", "spot"), default="own",
                       help="translate LTL with our own translator (default) or with Spot "
                            "(needs the peers extra)")
    group.add_argument("--hoa", metavar="FILE.hoa",
                       help="objective as a deterministic automaton in HOA format; its "
                            "atomic propositions name labels of the model")
    group.add_argument("--parity", metavar="EXPR",
                       help="PRISM models: a priority for every state, as an integer "
                            "expression over the model's variables (min-even parity)")
    group.add_argument("--target", metavar="S1,S2",
                       help="Cassandra models: reach one of these states (file state names)")
    group.add_argument("--avoid", metavar="S1,S2",
                       help="Cassandra models: never visit these states before the target")
    group.add_argument("--no-fix-deadlocks", action="store_true",
                       help="PRISM models: a state without enabled command is an error "
                            "(default: it gets a self-loop, as in PRISM)")
    group.add_argument("--disabled-to-sink", action="store_true",
                       help="PRISM models: allow states with the same observation to enable "
                            "different actions; playing a disabled action then loses")
    group.add_argument("--max-states", type=positive_integer, metavar="N",
                       help="explicit engine: stop cleanly (exit status 3) when building the "
                            "model, the belief supports or the belief product creates more "
                            "than N states (default: no limit)")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="almostsure",
        description="Almost-sure objectives in POMDPs under finite-memory controllers.")
    parser.add_argument("--version", action="version", version=f"almostsure {__version__}")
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
    check.add_argument("--engine", choices=ENGINES, default="auto",
                       help="auto (default): the symbolic antichain layout where its "
                            "measured rule chooses it (a PRISM program with a reachability "
                            "or Buchi objective, large observation classes and many belief "
                            "supports), the explicit engine otherwise; explicit: supports as "
                            "bitmasks, state by state; symbolic: BDDs (see --layout; "
                            "--layout or --reorder alone select it)")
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
    check.add_argument("--raw-controller", action="store_true",
                       help="output the extracted controller as it is (uniform over every "
                            "allowed action) instead of the deterministic or weighted, "
                            "minimised one")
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
    add_show_controller(sub)
    tr = sub.add_parser("translate", help="translate LTL to a deterministic parity automaton",
                        description="Print the min-even deterministic parity automaton of an "
                                    "LTL formula in HOA format (like Spot's ltl2tgba -D -P -H).")
    tr.add_argument("formula", help="LTL formula, e.g. 'G F \"a\" & G F \"c\"'")
    tr.add_argument("--ltl-backend", choices=("own", "spot"), default="own",
                    help="our own translator (default) or Spot")
    tr.add_argument("--stats", action="store_true",
                    help="print the formula as read and the automaton's size and priorities "
                         "instead of the automaton")
    tr.add_argument("--max-states", type=positive_integer, metavar="N",
                    help="stop cleanly (exit status 3) when our translator's product of "
                         "monitors has more than N states")
    add_limit_arguments(tr)
    for subcommand in sub.choices.values():
        add_debug_argument(subcommand)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    command = {"check": _check, "verify": _verify, "simulate": _simulate,
               "show-controller": show_controller_command, "translate": _translate}[args.command]
    return run_command(command, args, (InputError, NotApplicable))


def _check(args: argparse.Namespace) -> int:
    outputs = command_files(args)          # bad paths are refused before anything is read
    with Limits(args.timeout, args.max_memory):     # a properties file may be a FIFO
        runs = properties_to_check(args)
    if runs is not None:
        return check_each(runs, _check, args.json, (InputError, NotApplicable))
    request = request_of(args)
    if args.shield and request.engine == "symbolic":
        raise InputError("--shield is read off the explicit engine's product: use --engine "
                         "explicit", args.file)
    if args.shield:
        request = replace(request, engine="explicit")   # auto: the engine that has shields
    display = ProgressDisplay(enabled=not args.quiet and not args.json)
    try:
        with limits(args.timeout, args.max_memory, args.max_nodes), display:
            result = solve(request, display.update)
    except LimitReached as err:
        outputs.commit({})                  # no earlier run's file passes for this run's
        print(f"almostsure: stopped: {err} during {display.phase}; statistics so far: "
              f"{_one_line(display.stats)}", file=sys.stderr)
        return EXIT_LIMIT
    except WitnessRejected as err:
        print(f"almostsure: internal error: {err}", file=sys.stderr)
        return EXIT_INTERNAL
    wanted = tuple(name for name in OUTPUT_OPTIONS if getattr(args, name))
    outputs.commit({f"--{name}": text for name, text in result.output_texts(wanted).items()})
    if args.json:
        print(json.dumps(result.to_dict(), indent=1))
    else:
        print(_report(result, args))
    if result.check_stopped is not None:
        return EXIT_UNCHECKED
    return EXIT_WINNING if result.verdict else EXIT_NOT_WINNING


def _one_line(stats: dict[str, int]) -> str:
    return ", ".join(f"{key} {value}" for key, value in stats.items()) or "none"


def _report(result: Result, args: argparse.Namespace) -> str:
    """The text answer of ``check``."""
    loaded, file, stats = result.loaded, args.file, result.stats
    verdict = ("YES: a finite-memory controller wins almost surely" if result.verdict
               else "NO: no finite-memory controller wins almost surely")
    info = dict(loaded.info, sink=has_sink(loaded))
    info.setdefault("states", stats["states"])
    lines = [f"model:      {loaded.name or file} ({file})"]
    lines += [f"{key + ':':11} {value}" for key, value in loaded.describe]
    lines += [f"verdict:    {verdict}",
              f"why:        {result.why}",
              f"method:     {method_line(result.method, result.reason)}",
              f"sizes:      {sizes_line(info, stats)}"]
    if result.engine == "symbolic":
        lines.append(f"bdd:        {stats['layout']} layout on {stats['bdd_backend']}, "
                     f"{stats['bdd_vars']} variables, peak {stats['bdd_peak_nodes']} live "
                     f"nodes, {stats['bdd_final_nodes']} at the end")
    if result.controller is not None:
        written = [f"written to {path}" for path in (args.controller, args.dot) if path]
        lines.append(f"controller: {controller_summary(result.controller_fields)}"
                     f"{', ' + ', '.join(written) if written else ''}; {result.check_message}")
    elif result.certificate is not None:
        lines.append(f"controller: belief-support memory (more than {LISTED_LIMIT} supports "
                     f"reachable, not listed); {result.check_message}")
    if result.certificate is not None and args.certificate:
        lines.append(f"certificate: written to {args.certificate}")
    lines += [f"why not:    {line}" for line in explanation_lines(result.explanation)]
    lines.append("time:       " + ", ".join(f"{phase} {t:.3f}s"
                                            for phase, t in result.times.items()))
    return "\n".join(lines)


def _verify(args: argparse.Namespace) -> int:
    command_files(args)
    with Limits(args.timeout, args.max_memory):
        verification = verify(request_of(args), args.controller_file)
    print(verification.message)
    return EXIT_WINNING if verification.ok else EXIT_NOT_WINNING


def _simulate(args: argparse.Namespace) -> int:
    """One trace, printed as it runs, or the count of witnesses over ``--runs`` traces (no
    trace is kept whole)."""
    command_files(args)
    with Limits(args.timeout, args.max_memory):
        run = simulation(request_of(args), args.controller_file)
        g = run.loaded.pomdp
        try:
            if args.runs == 1:
                print("time | state | observation | node | action | support size | priority")
                for step in next(run.traces(args.steps, args.seed)):
                    print(f"{step.time} | {g.states[step.state]} | "
                          f"{g.observations[step.observation]} | {step.node} | "
                          f"{step.action or '-'} | {step.support_size} | {step.priority}")
                return EXIT_WINNING
            if run.loaded.reach_target is None:
                witnesses = run.witnesses(args.runs, args.steps, args.seed)
            else:
                hits = [t for t in run.reach_times(args.runs, args.steps, args.seed)
                        if t is not None]
        except ValueError as err:
            raise InputError(str(err), args.controller_file) from None
    if run.loaded.reach_target is None:
        print(f"{witnesses} of {args.runs} runs had an even minimum priority over the second "
              f"half ({witnesses / args.runs:.3f})")
        return EXIT_WINNING
    mean = f"; mean steps to it {sum(hits) / len(hits):.2f}" if hits else ""
    print(f"{len(hits)} of {args.runs} runs reached the target ({len(hits) / args.runs:.3f})"
          f"{mean}")
    return EXIT_WINNING


def _translate(args: argparse.Namespace) -> int:
    from almostsure.frontend.automata.hoa import write_hoa
    from almostsure.frontend.ltl.translate import translate
    from almostsure.frontend.props import parse_ltl, show
    from almostsure.frontend.spot_backend import spot_translate
    formula = parse_ltl(args.formula)
    start = time.perf_counter()
    with Limits(args.timeout, args.max_memory):
        automaton = (spot_translate(formula) if args.ltl_backend == "spot"
                     else translate(formula, max_states=args.max_states))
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
