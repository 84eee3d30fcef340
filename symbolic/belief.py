r"""The belief-observation POMDP G-hat (ALGORITHM.md 5) on BDDs, over a support layout.

States are v = (o, J): an observation o and a position J of its support S.  Two products:

* :func:`guess_product`, G-hat of the coBuchi POMDP H with Good: o = (phase, S, r), r a set
  of positions (the guessed recurrent set R).  The action phase (phase = 0) plays an action
  a; the memory phase (phase = 1) is the controller's choice rho of the next guess R'
  (ALGORITHM.md 6.8, item 5: a move of the controller, never of nature):

      E_act  = ~ph /\ ph' /\ rho = {} /\ member /\ trans(S, J, a, S', J') /\ Forced
      Forced = /\_k (r'[k] <=> \E J. r[J] /\ step(S, J, a, S', J' = k))   (F = Post(R, a) & Y')
      E_mem  = ph /\ ~ph' /\ member /\ S' = S /\ J' = J /\ r' = rho /\ a = 0 /\ Cons
      Cons   = /\_k (r[k] => rho[k]) /\ (rho[k] => good_k(S))           (F <= R' <= Y' & Good)
      Dead   = ph /\ \/_k r[k] /\ ~good_k(S)                                 (F not inside Good)

  A memory-phase observation is (S', F): the memory observations <Y, R, a, z> with the same
  Upd(Y, a, z) and forced set F are merged, an exact quotient (as in explicit/product.py).
  It is dead (Cons is empty: no move) iff F is not inside Good.  The initial observation is
  the memory observation ({q0}, {}): its choices are R0 <= {q0} & Good.  Targets:
  T-hat = ~ph /\ r[J].
* :func:`support_product`, the (state, support) product of ALGORITHM.md 8.2: o = S, moves
  are the actions, E = member /\ trans; targets are a base predicate.

E_act is kept as a conjunction of its parts (``ops.Relation``): in the full layout the belief
update and the forced set are both maps of K interleaved bits, and their product has tens of
millions of nodes on the paper's 4x4 grid.  Only the observations reachable from the initial
one are kept (a forward fixpoint).

The operators of ALGORITHM.md 6.6 on a belief-observation POMDP ``g``: its states
v = (o, j) are an observation o and a hidden position j; its edges E(v, alpha, v') are a
disjunction of :class:`ops.Relation` s (conjunctions kept apart, never multiplied out), and
Gamma(o, alpha) are its available moves:

    inW'(v')        := W(Obs(v'))                                  (W on the primed copy)
    AllowR(W)(o, a) := Gamma(o, a) /\ ~\E j, v'. E(v, a, v') /\ ~inW'(v')
    Pre(W)(o)       := \E a. AllowR(W)(o, a)
    Apre(W, X)(v)   := W(Obs(v)) /\ \E a. AllowR(W)(Obs(v), a) /\ \E v'. E(v, a, v') /\ X'(v')
    ObsCover(U)(o)  := \A j. member(o, j) => U(o, j)

Successors of reachable states are reachable, so ~inW' is conjoined with the reachable
observations: it changes nothing on them and keeps the intermediate BDDs small.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from . import backend, bits, ops
from .backend import Bdd
from .ops import Relation, chain, exist, reachable, relprod, rename
from .supports import SupportLayout, set_image


@dataclass(frozen=True)
class BeliefPomdp:
    """A belief-observation POMDP on BDDs: the data of the operators in :mod:`symbolic.ops`.

    ``obs_groups`` are the observation's groups, ``layout.position`` the hidden ones; the
    ``*_vars`` are quantification sets, ``to_next``/``from_next`` prime and unprime the state
    groups.  ``edges`` = E(v, alpha, v') (a disjunction of relations), ``moves`` =
    Gamma(o, alpha), ``dead`` the observations without a move, ``member`` = "J is a position
    of o's support", ``observations`` the reachable observations (found in ``rounds``
    forward steps), ``states`` their states, ``next_observations`` the primed copy of
    ``observations``, ``initial`` the initial observation, ``target`` the targets.
    """

    layout: SupportLayout
    guesses: bool
    obs_groups: tuple[str, ...]
    obs_vars: frozenset[str]
    hidden_vars: frozenset[str]
    move_vars: frozenset[str]
    next_vars: frozenset[str]
    next_hidden: frozenset[str]
    to_next: dict[str, str]
    from_next: dict[str, str]
    edges: tuple[Relation, ...]
    moves: Bdd
    dead: Bdd
    member: Bdd
    observations: Bdd
    states: Bdd
    next_observations: Bdd
    initial: Bdd
    target: Bdd
    rounds: int

    def count(self, u: Bdd, hidden: bool = True) -> int:
        """Number of states in ``u`` (a BDD over the state groups), or of observations
        (``hidden=False``, a BDD over the observation groups)."""
        nvars = len(self.obs_vars | (self.hidden_vars if hidden else frozenset()))
        return int(self.layout.enc.bdd.count(u, nvars=nvars))

    @property
    def action_states(self) -> Bdd:
        """The reachable states of the action phase ((q, Y, R) triples, or (s, Y) pairs)."""
        if not self.guesses:
            return self.states
        return self.states & ~self.layout.enc.var("phase", 0)


def _product(layout: SupportLayout, guesses: bool, obs_groups: tuple[str, ...],
             move_groups: tuple[str, ...], edges: tuple[Relation, ...], moves: Bdd,
             dead: Bdd, initial: Bdd, target: Bdd) -> BeliefPomdp:
    """The product with its reachable observations (``initial`` stands in for the sets that
    the forward fixpoint computes)."""
    enc = layout.enc
    state_groups = obs_groups + layout.position
    skeleton = BeliefPomdp(
        layout, guesses, obs_groups, enc.vars(obs_groups), enc.vars(layout.position),
        enc.vars(move_groups), enc.vars(state_groups, primed=True),
        enc.vars(layout.position, primed=True), enc.priming(state_groups),
        enc.unpriming(state_groups), edges, moves, dead, layout.member, initial, initial,
        initial, initial, target, 0)
    observations, rounds = reachable(initial, lambda o: successors(skeleton, o))
    return replace(skeleton, observations=observations, states=observations & layout.member,
                   next_observations=ops.rename(observations, enc.priming(obs_groups)),
                   rounds=rounds)


def guess_product(layout: SupportLayout) -> BeliefPomdp:
    """G-hat over ``layout``, whose ``marked["good"]`` is Good (see the module docstring)."""
    enc, bdd = layout.enc, layout.enc.bdd
    if len(layout.position) != 1:
        raise ValueError(f"the {layout.name} layout has no guess product: its positions are "
                         "the model's states, guesses need numbered positions")
    width, support, [position] = layout.positions, layout.support, layout.position
    phase, phase_next = enc.var("phase", 0), enc.var("phase", 0, primed=True)
    no_rho = bdd.cube({name: False for name in enc.bits("rho")})
    first_action = enc.eq("a", 0)
    cons, dead = bdd.true, bdd.false
    for k in range(width):
        good_k = ops.exist(ops.cofactor(layout.marked["good"],
                                        bits.literals(enc.bits(position), k)),
                           enc.vars([position]))
        r_k, rho_k = enc.var("r", k), enc.var("rho", k)
        cons &= r_k.implies(rho_k) & rho_k.implies(good_k)
        dead |= r_k & ~good_k
    forced = set_image(enc, position, "r", "r", layout.step, width)
    act = Relation.of(~phase & phase_next & no_rho & layout.member, *layout.trans, *forced)
    keep = bdd.true
    for group in support + layout.position:
        keep &= enc.same(group)
    mem = Relation.of(phase & ~phase_next & layout.member & keep & enc.same("rho", "r")
                      & first_action & cons)
    moves = ((~phase & bits.less_than(bdd, enc.bits("a"), layout.base.num_actions) & no_rho)
             | (phase & first_action & cons))
    initial = (phase & ops.exist(layout.initial, enc.vars([position]))
               & enc.set_eq("r", []))
    target = ~phase & layout.member & bits.table(bdd, enc.bits(position),
                                                 [enc.var("r", k) for k in range(width)])
    return _product(layout, True, ("phase",) + support + ("r",), ("a", "rho"), (act, mem),
                    moves, phase & dead, initial, target)


def support_product(layout: SupportLayout) -> BeliefPomdp:
    """The (state, support) product over ``layout``, targets ``marked["target"]``."""
    enc = layout.enc
    moves = bits.less_than(enc.bdd, enc.bits("a"), layout.base.num_actions)
    initial = ops.exist(layout.initial, enc.vars(layout.position))
    return _product(layout, False, layout.support, ("a",),
                    (Relation.of(layout.member, *layout.trans),), moves, enc.bdd.false, initial,
                    layout.marked["target"])


def moves_to(g: BeliefPomdp, source: Bdd) -> Bdd:
    r"""\E j, j'. source(o, j, a) /\ E(o, j, a, o', j'): the moves (o, a, o') out of ``source``."""
    qvars = g.hidden_vars | g.next_hidden
    result = source.bdd.false
    for relation in g.edges:
        result |= chain(source, relation, qvars)
    return result


def successors(g: BeliefPomdp, obs: Bdd, allowed: Bdd | None = None) -> Bdd:
    r"""The observations reached from ``obs`` in one move (of ``allowed`` if given)."""
    source = obs if allowed is None else obs & allowed
    return rename(exist(moves_to(g, source), g.obs_vars | g.move_vars), g.from_next)


def allow(g: BeliefPomdp, w: Bdd) -> Bdd:
    r"""AllowR(W)(o, a) = Gamma(o, a) /\ ~\E j, v'. E(v, a, v') /\ ~W'(Obs(v'))."""
    outside = g.next_observations & ~rename(w, g.to_next)
    qvars = g.hidden_vars | g.next_vars
    leaving = w.bdd.false
    for relation in g.edges:
        leaving |= chain(outside, relation, qvars, backward=True)
    return g.moves & ~leaving


def pre(g: BeliefPomdp, allowed: Bdd) -> Bdd:
    r"""Pre(W)(o) = \E a. AllowR(W)(o, a), given ``allowed`` = AllowR(W)."""
    return exist(allowed, g.move_vars)


def apre(g: BeliefPomdp, w: Bdd, allowed: Bdd, x: Bdd) -> Bdd:
    r"""Apre(W, X)(v) = W(Obs(v)) /\ \E a. AllowR(W)(Obs(v), a) /\ \E v'. E(v, a, v') /\ X'(v')."""
    x_next = rename(x, g.to_next)
    reach_x = x.bdd.false
    for relation in g.edges:
        reach_x |= chain(x_next, relation, g.next_vars, backward=True)
    return w & relprod(allowed, reach_x, g.move_vars)


def obs_cover(g: BeliefPomdp, u: Bdd) -> Bdd:
    r"""ObsCover(U)(o) = \A j. member(o, j) => U(o, j)."""
    return backend.or_forall(~g.member, u, g.hidden_vars)
