"""The controller a ``check`` run outputs, as the report, ``--json`` and ``show-controller``
describe it (the post-processing itself is ``explicit/controller_shrink.py``, which the
application runs with the independent checker).

``shrunk`` is the post-processing's :class:`explicit.controller_shrink.Shrunk` (its
``kind`` and ``sizes``), None when the extracted controller is output as it is;
``check_stopped`` the limit that stopped the check, if one did.
"""

from __future__ import annotations

import argparse
from typing import Any

from .controller_json import controller_from_json, read_json_object
from .controller_text import show_controller


def controller_fields(controller: Any, shrunk: Any, check_stopped: str | None) -> dict[str, Any]:
    """The ``--json`` keys of the output ``controller`` (README: ``controller_kind``,
    ``controller_output_nodes``, ``controller_sizes``, ``check_stopped``)."""
    if controller is None:
        kind = None
    elif shrunk is not None:
        kind = shrunk.kind
    else:
        kind = "uniform"
    return {"controller_kind": kind,
            "controller_output_nodes": None if controller is None else controller.num_nodes,
            "controller_sizes": None if shrunk is None else shrunk.sizes,
            "check_stopped": check_stopped}


def controller_summary(fields: dict[str, Any]) -> str:
    """The report's words for the output controller of :func:`controller_fields`: '6 nodes,
    deterministic (16 extracted, 8 deterministic, 6 minimised)', '73 nodes, randomised at 20
    nodes (146 extracted, deterministic one of 27 rejected, 73 minimised)', '16 nodes' (the
    extracted one) or '16 nodes, extracted, unchecked' (a limit stopped the check)."""
    count = fields["controller_output_nodes"]
    text = f"{count} node{'' if count == 1 else 's'}"
    sizes = fields["controller_sizes"]
    if sizes is None:
        return text if fields["check_stopped"] is None else text + ", extracted, unchecked"
    if fields["controller_kind"] == "deterministic":
        kind, det = "deterministic", f"{sizes['deterministic']} deterministic"
    else:
        kind = f"randomised at {sizes['randomised_nodes']} nodes"
        det = f"deterministic one of {sizes['deterministic']} rejected"
    return f"{text}, {kind} ({sizes['uniform']} extracted, {det}, {sizes['minimised']} minimised)"


def add_show_controller(sub: Any) -> None:
    """The ``show-controller`` subcommand's options."""
    show = sub.add_parser("show-controller", help="print a controller file compactly",
                          description="Print a controller file as text: per node its "
                                      "action(s) and where each observation leads.")
    show.add_argument("controller_file", metavar="CONTROLLER.json")


def show_controller_command(args: argparse.Namespace) -> int:
    """``almostsure show-controller FILE``: the text form of ``controller_text.py``."""
    data = read_json_object(args.controller_file)
    controller = controller_from_json(data, args.controller_file)
    print(show_controller(controller, str(data.get("model", ""))), end="")
    return 0
