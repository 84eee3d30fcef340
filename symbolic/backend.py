"""The BDD backend: the only module of the project that imports ``dd`` (BDD.md 1, 2 and 4).

``new_bdd()`` gives a ``dd.cudd`` manager (CUDD 3.0.0), or a ``dd.autoref`` manager where the
CUDD wheel is missing; ``backend_name`` says which.  The shims hide the differences between the
two: ``and_exists``/``or_forall`` are module functions of ``dd.cudd`` and missing from
``dd.autoref`` (BDD.md 4.3); ``stats`` reads CUDD's statistics without its warning about the
unit of ``mem`` (BDD.md 4.6); ``cubes`` walks a BDD's paths with complemented edges resolved.
``counting_nodes(max_memory_mb)`` also gives every CUDD manager made in it that memory limit
of its own, and turns CUDD's failure to allocate under it into ``LimitReached``: the
``--max-memory`` watchdog cannot stop a single long CUDD operation.
"""

from __future__ import annotations

import traceback
import warnings
from contextlib import contextmanager
from collections.abc import Collection, Iterator, Sequence
from typing import Any

import dd.autoref as _autoref

from almostsure.frontend.limits import LimitReached

try:
    import dd.cudd as _cudd
except ImportError:  # pragma: no cover - the CUDD wheel is missing on this platform
    _cudd = None

INITIAL_CACHE = 2**12
"""Initial size of CUDD's computed table: its default (2^18 entries) costs 7 ms per manager,
which dominated the solver on small models (measured by the differential harness)."""

Manager = Any
"""A ``dd.cudd.BDD`` or ``dd.autoref.BDD``."""
Bdd = Any
"""A node (``Function``) of either backend."""


class NodeCount:
    """The managers made while this count is open (see :func:`counting_nodes`)."""

    def __init__(self, max_memory_mb: int | None = None) -> None:
        self.managers: list[Manager] = []
        self.max_memory_mb = max_memory_mb

    def live_nodes(self) -> int:
        """Live nodes of all these managers now (called between BDD operations only: dd
        holds the GIL during an operation)."""
        return sum(len(bdd) for bdd in self.managers)


_OPEN_COUNTS: list[NodeCount] = []


@contextmanager
def counting_nodes(max_memory_mb: int | None = None) -> Iterator[NodeCount]:
    """Every manager :func:`new_bdd` makes inside the block joins the yielded count (for the
    ``--max-nodes`` watchdog), with CUDD's memory limit set to ``max_memory_mb``; the count
    lets go of them when the block ends."""
    count = NodeCount(max_memory_mb)
    _OPEN_COUNTS.append(count)
    try:
        yield count
    except ValueError as err:               # dd's answer to a NULL node: CUDD's limit
        if max_memory_mb is None or "NULL" not in str(err):
            raise
        raise LimitReached(f"memory limit of {max_memory_mb} MB reached (CUDD could not "
                           "allocate)") from None
    finally:
        _OPEN_COUNTS.remove(count)
        count.managers.clear()


def new_bdd(kind: str | None = None, reordering: bool = True) -> Manager:
    """A fresh manager: ``kind`` "cudd" or "autoref", by default CUDD when it is installed.

    Dynamic reordering is switched on only for CUDD: autoref's sifting is pure Python and
    triggered on growth, which is 50-500 times slower (BDD.md 4.1).
    """
    kind = kind or ("cudd" if _cudd is not None else "autoref")
    if kind == "cudd":
        if _cudd is None:
            raise RuntimeError("dd.cudd is not installed (dd wheels exist for CPython 3.11-3.13)")
        bdd = _cudd.BDD(initial_cache_size=INITIAL_CACHE)  # CUDD grows it when it pays
        bdd.configure(reordering=reordering)
    elif kind == "autoref":
        bdd = _autoref.BDD()
    else:
            raise ValueError(f"unknown BDD backend {kind!r}; expected 'cudd' or 'autoref'")
    for count in _OPEN_COUNTS:
        count.managers.append(bdd)
        if count.max_memory_mb is not None and backend_name(bdd) == "cudd":
            bdd.configure(max_memory=count.max_memory_mb * 2**20)
    return bdd


def backend_name(bdd: Manager) -> str:
    """'cudd' or 'autoref'."""
    return "cudd" if _cudd is not None and isinstance(bdd, _cudd.BDD) else "autoref"


def group_pairs(bdd: Manager, names: Collection[str]) -> None:
    """Keep each named variable and the one below it together when CUDD sifts (BDD.md 4.1)."""
    if backend_name(bdd) == "cudd" and names:
        bdd.group({name: 2 for name in names})


def move_to_top(bdd: Manager, names: Sequence[str]) -> None:
    """Put the variables ``names`` on top of the order, in this order, keeping the relative
    order of the others (existing BDDs stay valid: this is a reordering)."""
    chosen = set(names)
    rest = sorted((v for v in bdd.vars if v not in chosen), key=bdd.level_of_var)
    order = {v: level for level, v in enumerate([*names, *rest])}
    (_cudd.reorder if backend_name(bdd) == "cudd" else _autoref.reorder)(bdd, order)


def and_exists(u: Bdd, v: Bdd, qvars: Collection[str]) -> Bdd:
    r"""\E qvars: u /\ v (the relational product)."""
    if not qvars:
        return u & v
    if _cudd is not None and isinstance(u, _cudd.Function):
        return _cudd.and_exists(u, v, qvars)
    return u.bdd.exist(qvars, u & v)


def or_forall(u: Bdd, v: Bdd, qvars: Collection[str]) -> Bdd:
    r"""\A qvars: u \/ v (the universal counterpart of :func:`and_exists`)."""
    if not qvars:
        return u | v
    if _cudd is not None and isinstance(u, _cudd.Function):
        return _cudd.or_forall(u, v, qvars)
    return u.bdd.forall(qvars, u | v)


def let(u: Bdd, mapping: dict[str, Any]) -> Bdd:
    """Rename (str values), cofactor (bool values) or compose (BDD values); {} gives ``u``."""
    return u.bdd.let(mapping, u) if mapping else u


def nodes(u: Bdd) -> int:
    """Number of nodes under the root ``u``."""
    return u.dag_size


def stats(bdd: Manager) -> dict[str, Any]:
    """Backend, variables, live and peak node counts and reordering figures, without warnings.

    autoref keeps no peak, so its ``peak_live_nodes`` is the current table size.
    """
    if backend_name(bdd) == "cudd":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            raw = bdd.statistics()
        return {"backend": "cudd", "vars": raw["n_vars"], "live_nodes": len(bdd),
                "peak_live_nodes": raw["peak_live_nodes"],
                "reorderings": raw["n_reorderings"], "reordering_time": raw["reordering_time"]}
    return {"backend": "autoref", "vars": len(bdd.vars), "live_nodes": len(bdd),
            "peak_live_nodes": len(bdd), "reorderings": 0, "reordering_time": 0.0}


def cofactors(u: Bdd, top: Collection[str]) -> Iterator[tuple[dict[str, bool], Bdd]]:
    """The pairs (partial assignment of the variables ``top``, cofactor of ``u``) along the
    paths of ``u`` through ``top``, stopping at the first node below them; FALSE cofactors are
    left out.  ``top`` must lie above every other variable of ``u`` in the order."""
    bdd = u.bdd
    false = bdd.false
    path: list[tuple[str, bool]] = []
    stack: list[tuple[Bdd, int, str | None, bool]] = [(u, 0, None, False)]
    while stack:
        node, depth, var, value = stack.pop()
        del path[depth:]
        if var is not None:
            path.append((var, value))
        if node == false:
            continue
        if node == bdd.true or node.var not in top:
            yield dict(path), node
            continue
        low, high = node.low, node.high
        if node.negated:
            low, high = ~low, ~high
        here = len(path)
        stack.append((high, here, node.var, True))
        stack.append((low, here, node.var, False))


def cubes(u: Bdd) -> Iterator[dict[str, bool]]:
    """The paths of ``u`` to TRUE as partial assignments (variables off the path are free).

    Faster than ``pick_iter`` when the caller expands the free variables itself; iterative, so
    paths may be longer than Python's recursion limit.
    """
    for path, _ in cofactors(u, u.bdd.vars):
        yield path


def pick(u: Bdd, care_vars: Collection[str]) -> dict[str, bool] | None:
    """One satisfying assignment of ``u`` over ``care_vars`` (None if ``u`` is FALSE)."""
    return u.bdd.pick(u, care_vars=set(care_vars))


def live_nodes(bdd: Manager) -> int:
    """The manager's node count (cudd: live nodes; autoref: its whole table)."""
    return len(bdd)


def without_frames(err: BaseException) -> BaseException:
    """``err`` with the locals of its traceback's frames cleared and the traceback dropped:
    an error raised in the middle of BDD work would otherwise keep BDDs alive (through
    frames, which a cycle may keep until the garbage collector frees them in any order,
    the manager before its nodes)."""
    traceback.clear_frames(err.__traceback__)
    return err.with_traceback(None)
