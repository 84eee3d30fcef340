"""A PRISM POMDP with a co-safety LTL objective, written as one PRISM file whose objective is
plain reachability, so that a tool that only checks ``P [F target]`` (Storm's qualitative
POMDP analysis) can be compared with ours on the same file.

Construction.  Let A be our deterministic parity automaton for the formula (frontend/ltl) and
U its universal states (every run from them accepts).  The formula is co-safety in the sense
used here when A accepts exactly the words whose run reaches U: checked exactly, by language
equivalence of A with the automaton B that has A's graph and priority 0 on the edges leaving
U, 1 elsewhere (``frontend.automata.parity.are_equivalent``).  The file is the model followed
by one module with a hidden variable q (A's state, initially A's initial state) and, for every
action a of the model and every edge q -a's letter-> q' of A, a command synchronised on a:

    [a] q=i & (letters of the state that lead to j) -> (q'=j);

where a letter over the atomic propositions p1..pn is the conjunction of each p_k (the model's
label expression substituted for ``"label"``) or its negation.  The automaton reads the
letter of the state the step leaves, so after k steps q is A's state after reading the labels
of s_0..s_{k-1}, and ``label "accept" = q in U`` holds at step k+1 iff the prefix s_0..s_k is a
good prefix.  Every path is infinite (the model has no deadlocks after PRISM's fix), so for
every observation-based controller (q is not observable: the observations are the model's)

    Pr[ F "accept" ] in the product = Pr[ formula ] in the model,

and the almost-sure verdicts agree.  Every command of the model must carry an action (an
unlabelled command would step without the automaton); renamed modules are refused.

    python -m experiments.cosafety_product MODEL.prism --props FILE.props --property NAME \
        -o PRODUCT.prism
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Mapping

from almostsure.frontend.automata.cleanup import universal_states
from almostsure.frontend.automata.parity import are_equivalent
from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import Automaton
from almostsure.frontend.ltl.translate import atom_expressions, translate
from almostsure.frontend.prism_ast import Expr, LabelRef, Module, Program
from almostsure.frontend.prism_parser import parse_program
from almostsure.frontend.prism_semantics import map_expr
from almostsure.frontend.props import Formula, read_properties, select_property, show, show_expr
from almostsure.frontend.textfile import read_text

ACCEPT = "accept"
REACH_ACCEPT = f'Pmax=? [ F "{ACCEPT}" ]'


def reaches_universal(automaton: Automaton) -> bool:
    """Whether ``automaton`` accepts exactly the words whose run reaches a universal state."""
    target = universal_states(automaton)
    reach = tuple(tuple((t, 0 if q in target else 1) for t, _ in row)
                  for q, row in enumerate(automaton.step))
    return are_equivalent(automaton, dataclasses.replace(automaton, step=reach))


def substitute_labels(expr: Expr, labels: Mapping[str, Expr], file: str) -> Expr:
    """``expr`` with every ``"label"`` replaced by the model's label expression."""
    def sub(e: Expr) -> Expr | None:
        if not isinstance(e, LabelRef):
            return None
        if e.name not in labels:
            raise InputError(f'"{e.name}" is not a label of the model (labels: '
                             f'{", ".join(sorted(labels)) or "none"})', file, e.pos.line,
                             e.pos.column)
        return substitute_labels(labels[e.name], labels, file)
    return map_expr(expr, sub)


def model_actions(program: Program) -> list[str]:
    """The actions of the model's commands, in order of first use; InputError if the product
    module could not follow every step (unlabelled commands, renamed modules)."""
    actions: dict[str, None] = {}
    for module in program.modules:
        if not isinstance(module, Module):
            raise InputError(f"renamed module {module.name} is not supported by the product",
                             program.file, module.pos.line, module.pos.column)
        for command in module.commands:
            if command.action is None:
                raise InputError("an unlabelled command steps without the automaton; give it "
                                 "an action", program.file, command.pos.line, command.pos.column)
            actions[command.action] = None
    return list(actions)


def product_text(model_text: str, file: str, formula: Formula) -> str:
    """The PRISM file described in the module docstring: ``model_text`` and the automaton."""
    program = parse_program(model_text, file)
    automaton = translate(formula)
    if not reaches_universal(automaton):
        raise InputError(f"{show(formula)} is not co-safety: its automaton does not accept "
                         "exactly the words that reach an accepting sink", file)
    labels = {label.name: label.expr for label in program.labels}
    if ACCEPT in labels:
        raise InputError(f'the model already has a label "{ACCEPT}"', file)
    atoms = {ap: show_expr(substitute_labels(expr, labels, file))
             for ap, expr in atom_expressions(formula).items()}
    taken = {v.name for m in program.modules if isinstance(m, Module) for v in m.variables}
    taken |= {v.name for v in program.globals} | {f.name for f in program.formulas}
    taken |= {c.name for c in program.constants}
    variable = next(name for name in (f"aut{i}" if i else "aut" for i in range(len(taken) + 1))
                    if name not in taken)
    target = sorted(universal_states(automaton))
    lines = ["", f"// The automaton of {show(formula)} ({automaton.num_states} states, "
             f"accepting sink{'s' if len(target) > 1 else ''} {target}),",
             "// generated by experiments/cosafety_product.py: reaching \"accept\" is the "
             "formula.", f"module {variable}_automaton",
             f"  {variable} : [0..{automaton.num_states - 1}] init {automaton.initial};"]
    for action in model_actions(program):
        for q, row in enumerate(automaton.step):
            for successor in sorted({t for t, _ in row}):
                letters = [automaton.letters[i] for i, (t, _) in enumerate(row)
                           if t == successor]
                guard = f"{variable}={q}"
                if len(letters) < len(row):
                    guard += " & (" + " | ".join(
                        "(" + " & ".join(atoms[ap] if ap in letter else f"!{atoms[ap]}"
                                         for ap in automaton.aps) + ")"
                        for letter in letters) + ")"
                lines.append(f"  [{action}] {guard} -> ({variable}'={successor});")
    lines += ["endmodule", "",
              f'label "{ACCEPT}" = ' + " | ".join(f"{variable}={q}" for q in target) + ";"]
    return model_text.rstrip("\n") + "\n" + "\n".join(lines) + "\n"


def write_product(model: Path, props: Path, prop: str, out: Path) -> Path:
    """Write the product of ``model`` and property ``prop`` of ``props`` to ``out``."""
    formula = select_property(read_properties(props), prop, str(props)).path
    out.write_text(product_text(read_text(model), str(model), formula), encoding="utf-8")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", type=Path)
    parser.add_argument("--props", type=Path, required=True)
    parser.add_argument("--property", required=True, help="name or 1-based index")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args()
    try:
        write_product(args.model, args.props, args.property, args.output)
    except InputError as error:
        raise SystemExit(f"cosafety_product.py: {error}") from None


if __name__ == "__main__":
    main()
