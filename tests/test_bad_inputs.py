"""Hostile inputs: every file of ``tests/bad_inputs/`` (and a few huge ones generated here)
must give exactly one line ``almostsure: error: FILE:LINE:COL: message`` on stderr, exit
status 2 (3 for a ``--max-states`` stop), no traceback, no hang and no output file.

The table pins the message of every corpus file.  Arguments follow the file's extension:
models are checked with ``--controller``, ``--dot`` and ``--shield`` pointing into an empty
folder, properties (``.props``), LTL formulas (``.ltl``, passed with ``--ltl``) and automata
(``.hoa``) are objectives of ``models/prism/shuttle.prism``, and controllers (``.json``) are
verified against ``models/pps/learn_then_exploit.txt``.  The end of the file fuzzes the readers
that have no mutation test elsewhere (HOA, DRN, controller JSON).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from almostsure.frontend.automata.hoa import parse_hoa
from almostsure.cli import main
from almostsure.frontend.controller_json import controller_to_json, read_controller
from almostsure.frontend.drn import parse_drn
from almostsure.frontend.errors import InputError
from almostsure.frontend.pps import read_pps

ROOT = Path(__file__).resolve().parents[1]
BAD = ROOT / "tests" / "bad_inputs"
SHUTTLE = ROOT / "models" / "prism" / "shuttle.prism"
LEARN = ROOT / "models" / "pps" / "learn_then_exploit.txt"
GOAL = 'Pmax=? [ F "goal" ]'
MAX_COMMITTED_BYTES = 100_000


@dataclass(frozen=True)
class Case:
    """The message after ``almostsure: error:`` (``stopped:`` for status 3), with ``{file}``
    for the input file, the extra arguments and the expected exit status."""

    message: str
    extra: tuple[str, ...] = ()
    status: int = 2

    def stderr(self, file: Path) -> str:
        kind = "error" if self.status == 2 else "stopped"
        return f"almostsure: {kind}: {self.message.replace('{file}', str(file))}\n"


CASES: dict[str, Case] = {
    "cassandra_bad_discount.pomdp": Case(
        "{file}:1:11: expected a discount factor (a number from 0 to 1), found 'fast'"),
    "cassandra_bad_start.pomdp": Case(
        '{file}:6:1: expected the start belief to sum to 1 (within 1e-05), found 1.4'),
    "cassandra_duplicate_state.pomdp": Case(
        "{file}:3:12: expected distinct state names, found 's0' again (first at line 3, column "
        "9)"),
    "cassandra_empty.pomdp": Case(
        "{file}:1:1: expected 'discount: <number>' in the preamble (before 'start', T, O and "
        "R), found end of file"),
    "cassandra_huge_count.pomdp": Case(
        "{file}:3:9: expected a number of states from 1 to 1000000, found '999999999999'"),
    "cassandra_huge_pairs.pomdp": Case(
        "{file}:4:1: 999999 states and 999 actions make 998999001 state-action pairs, expected "
        "at most 2000000"),
    "cassandra_index_out_of_range.pomdp": Case(
        "{file}:6:12: expected a state (a name from 'states:', an index from 0 to 1, or '*'), "
        "found '9' (out of range)"),
    "cassandra_inf.pomdp": Case(
        "{file}:6:16: expected a probability after 'T: a : s0 : s1', found 'inf'"),
    "cassandra_missing_observation.pomdp": Case(
        "{file}:8:1: expected the probabilities of O: a : s0 to sum to 1 (within 1e-05), found "
        "0 (no O entry sets this row)"),
    "cassandra_missing_states.pomdp": Case(
        "{file}:4:1: expected 'values: reward' or 'values: cost' in the preamble (before "
        "'start', T, O and R), found 'T'"),
    "cassandra_nan.pomdp": Case(
        "{file}:7:1: expected ':', 'uniform', 'identity' or 4 probabilities after 'T: a', "
        "found 'nan'"),
    "cassandra_negative.pomdp": Case(
        "{file}:7:1: expected a probability from 0 to 1, found '1.5'"),
    "cassandra_non_utf8.pomdp": Case(
        '{file}:2:10: invalid UTF-8 byte 0xff, expected a UTF-8 text file'),
    "cassandra_nul_byte.pomdp": Case(
        "{file}:3:10: expected a preamble line (discount:, values:, states:, actions:, "
        "observations:), 'start', 'T', 'O', 'R' or the end of the file, found '\\x00' (not "
        "allowed outside a comment)"),
    "cassandra_superscript_count.pomdp": Case(
        "{file}:3:9: expected a number of states or state names after 'states:', found '²' "
        "(not allowed outside a comment)"),
    "cassandra_sum_not_one.pomdp": Case(
        "{file}:7:5: expected the probabilities of T: a : s0 to sum to 1 (within 1e-05), found "
        "0.9 (last set here)"),
    "cassandra_truncated.pomdp": Case(
        "{file}:8:1: expected 4 probabilities for T: a (2 rows of 2), found 2 and then end of "
        "file"),
    "cassandra_unknown_action.pomdp": Case(
        "{file}:6:4: expected an action (a name from 'actions:', an index from 0 to 1, or "
        "'*'), found 'c' (not a declared action)"),
    "cassandra_unknown_state.pomdp": Case(
        "{file}:6:13: expected a state (a name from 'states:', an index from 0 to 1, or '*'), "
        "found 's7' (not a declared state)"),
    "cassandra_unknown_target.pomdp": Case(
        "--target: unknown state 's9', expected a state name of the file (states: s0, s1)",
        extra=("--target", "s9")),
    "drn_arabic_digit.drn": Case(
        "{file}:3:1: expected 'state <id> {<observation>} [<rewards>] [init] [labels]'"),
    "drn_count_mismatch.drn": Case(
        '{file}:4:1: @nr_states announces 5 states, but the model has 1'),
    "drn_duplicate_action.drn": Case("{file}:11:1: action a of state 0 is given twice"),
    "drn_empty.drn": Case("{file}:1:1: expected '@model' before the states"),
    "drn_fraction.drn": Case("{file}:10:1: expected a probability, found '1/0'"),
    "drn_huge_number.drn": Case(
        '{file}:9:1: state 99999999999999999999999 does not exist (the model has 1 states)'),
    "drn_huge_digits.drn": Case("{file}:5:1: number of 5000 digits, expected at most 1000 digits"),
    "drn_inf.drn": Case("{file}:10:1: probability inf is not between 0 and 1"),
    "drn_nan.drn": Case("{file}:10:1: probability nan is not between 0 and 1"),
    "drn_negative.drn": Case("{file}:10:1: probability 1.5 is not between 0 and 1"),
    "drn_no_init.drn": Case("{file}: expected exactly one initial state ('init'), found 0"),
    "drn_non_utf8.drn": Case("{file}:3:21: invalid UTF-8 byte 0xe9, expected a UTF-8 text file"),
    "drn_nul_byte.drn": Case(
        "{file}:1:1: expected '@type: POMDP' or '@type: MDP', found 'POMDP\\x00'"),
    "drn_observation_mismatch.drn": Case(
        '{file}: states 0 and 1 have observation 0 but different actions (a vs b)'),
    "drn_state_order.drn": Case(
        '{file}:8:1: expected state 0 (states are numbered in order), found state 1'),
    "drn_sum_not_one.drn": Case(
        '{file}:9:1: the probabilities of action a of state 0 sum to 0.9, expected 1'),
    "drn_truncated.drn": Case("{file}:9:1: action a of state 0 has no transitions"),
    "drn_two_init.drn": Case("{file}: expected exactly one initial state ('init'), found 2"),
    "drn_unknown_target.drn": Case("{file}:9:1: state 7 does not exist (the model has 2 states)"),
    "drn_wrong_type.drn": Case(
        "{file}:1:1: expected '@type: POMDP' or '@type: MDP', found 'CTMC'"),
    "hoa_alternating_start.hoa": Case(
        "{file}:3:9: alternating automaton: 'Start:' gives a conjunction of states, expected a "
        "single initial state (only deterministic automata are accepted)"),
    "hoa_ap_index_out_of_range.hoa": Case(
        "{file}:9:2: atomic proposition 3 is out of range, expected a number below 1 ('AP:' "
        "declares 1)"),
    "hoa_bad_acceptance.hoa": Case(
        "{file}:6:1: expected an acceptance condition (Inf(n), Fin(n), t, f or '('), found "
        "'--BODY--'"),
    "hoa_duplicate_state.hoa": Case(
        "{file}:10:8: state 0 is defined twice (first at line 8, column 8), expected one "
        "'State: 0'"),
    "hoa_empty.hoa": Case("{file}:1:1: expected an automaton ('HOA: v1'), found end of file"),
    "hoa_huge_number.hoa": Case(
        "{file}:2:9: number " + "9" * 197 + "... is too large, expected at most 2147483647"),
    "hoa_huge_states.hoa": Case(
        '{file}:2:9: number 99999999999999999999 is too large, expected at most 2147483647'),
    "hoa_no_header.hoa": Case(
        "{file}:1:1: expected 'HOA:' at the start of an automaton, found '--BODY--'"),
    "hoa_non_utf8.hoa": Case("{file}:2:11: invalid UTF-8 byte 0xe9, expected a UTF-8 text file"),
    "hoa_nondeterministic.hoa": Case(
        "{file}:10:1: nondeterministic automaton: state 0 has two edges on letter {delivery}: "
        "to 0 {0} (line 9, column 1) and to 0 {1} (line 10, column 1) (only deterministic "
        "automata are accepted)"),
    "hoa_nul_byte.hoa": Case("{file}:2:10: unexpected character '\\x00', expected a HOA token"),
    "hoa_state_out_of_range.hoa": Case(
        "{file}:9:5: state 5 is out of range, expected a state number below 1 ('States: 1')"),
    "hoa_superscript_digit.hoa": Case(
        "{file}:5:27: unexpected character '²', expected a HOA token"),
    "hoa_truncated.hoa": Case(
        "{file}:10:1: expected an edge, 'State:' or '--END--', found end of file"),
    "hoa_undeclared_set.hoa": Case(
        "{file}:9:8: acceptance set 7 is out of range, expected a set number below 2 (the "
        "number of sets in 'Acceptance:')"),
    "hoa_unknown_ap.hoa": Case(
        "{file}: atomic proposition 'nowhere' of the automaton is not a label of the model "
        "(labels: bump, deadlock, delivery, init)"),
    "hoa_unterminated_string.hoa": Case(
        '{file}:4:7: unterminated string, expected \'"\' before the end of file'),
    "json_action_not_string.json": Case("{file}: nodes[0].actions must be a list of action names"),
    "json_bool_node.json": Case('{file}: "initial" must be a list of node ids'),
    "json_duplicate_update.json": Case(
        "{file}: updates[1] repeats node 0, action 'a', observation 'zo'"),
    "json_empty.json": Case("{file}:1:1: invalid JSON: Expecting value"),
    "json_empty_next.json": Case(
        '{file}: updates[0].next is empty, expected at least one node id'),
    "json_huge_integer.json": Case(
        '{file}: invalid JSON: a number with too many digits, expected node ids'),
    "json_ids_out_of_order.json": Case('{file}: nodes[0] must be an object with "id": 0'),
    "json_nan_node.json": Case('{file}: "initial" must be a list of node ids'),
    "json_next_out_of_range.json": Case(
        '{file}: updates[0] must have a node id, an action, an observation and a list "next" '
        "of node ids"),
    "json_no_actions.json": Case(
        '{file}: nodes[0].actions is empty, expected the actions the node plays'),
    "json_no_initial.json": Case('{file}: "initial" is empty, expected at least one node id'),
    "json_non_utf8.json": Case("{file}:1:52: invalid UTF-8 byte 0xe9, expected a UTF-8 text file"),
    "json_not_object.json": Case(
        '{file}: not a controller: expected an object with "format": '
        '"almostsure-controller/2" (or "almostsure-controller/1")'),
    "json_nul_byte.json": Case("{file}:1:37: invalid JSON: Expecting ',' delimiter"),
    "json_truncated.json": Case("{file}:1:104: invalid JSON: Expecting ',' delimiter"),
    "json_unknown_action.json": Case(
        "{file}: the controller uses actions the model does not have: zap (the model's "
        "actions: a, b)"),
    "json_unknown_observation.json": Case(
        "{file}: the controller uses observations the model does not have: nowhere (the "
        "model's observations: zi, zo, zg, zb)"),
    "json_update_action_not_played.json": Case(
        "{file}: updates[0] is for action 'b', which node 0 does not play"),
    "json_wrong_format.json": Case(
        '{file}: not a controller: expected an object with "format": '
        '"almostsure-controller/2" (or "almostsure-controller/1")'),
    "ltl_dangling_operator.ltl": Case(
        "--ltl:1:17: expected '!', '(', '-', '<>', 'F', 'G', 'X', '[]', 'false', 'max', 'min', "
        '\'true\', a name, a number or a quoted name ("goal"), found end of input'),
    "ltl_empty.ltl": Case(
        "--ltl:1:1: expected '!', '(', '-', '<>', 'F', 'G', 'X', '[]', 'false', 'max', 'min', "
        '\'true\', a name, a number or a quoted name ("goal"), found end of input'),
    "ltl_huge_literal.ltl": Case(
        "--ltl:1:5: integer literal '" + "9" * 37 + "...' is too large, expected at most "
        "2147483647"),
    "ltl_int_atom.ltl": Case("--ltl:1:6: a state formula must be Boolean, but (s + 1) is int"),
    "ltl_probability_inside.ltl": Case(
        "--ltl:1:3: expected '!', '(', '-', '<', '<=', '<>', '=', '>', '>=', 'F', 'G', 'X', "
        "'[', '[]', 'false', 'max', 'min', 'true', a name, a number or a quoted name "
        '("goal"), found \'P\''),
    "ltl_unbalanced.ltl": Case("--ltl:1:16: expected ')', found end of input"),
    "ltl_undefined_variable.ltl": Case(
        "--ltl:1:6: unknown name y (variables and constants: s, DOCKED_LRV, AT_MRV_FACING, "
        "SPACE_TO_MRV, AT_LRV_BACK, AT_MRV_BACK, SPACE_TO_LRV, AT_LRV_FACING, DOCKED_MRV, "
        "DELIVERED, BUMP_LRV, BUMP_MRV)"),
    "ltl_unknown_label.ltl": Case(
        '--ltl:1:5: unknown label "nowhere" (labels: "init", "delivery", "bump", "deadlock")'),
    "ltl_unknown_operator.ltl": Case(
        "--ltl:1:16: expected '!=', '&', '*', '+', '-', '->', '/', '<', '<->', '<=', '<=>', "
        "'=', '=>', '>', '>=', '?', 'M', 'R', 'U', 'W', 'xor', '|' or end of input, found '^'"),
    "ltl_unterminated_quote.ltl": Case(
        "--ltl:1:5: expected '!', '(', '-', '<', '<=', '<>', '=', '>', '>=', 'F', 'G', 'X', "
        "'[', '[]', 'false', 'max', 'min', 'true', a name, a number or a quoted name "
        '("goal"), found \'"\''),
    "pps_bad_flag.txt": Case("{file}:2:17: expected T or F (initial-state flag), found 'X'"),
    "pps_duplicate_action.txt": Case(
        "{file}:3:14: duplicate action 'a' (first at line 3, column 11)"),
    "pps_duplicate_state.txt": Case(
        "{file}:2:22: duplicate state 's' (first at line 2, column 11)"),
    "pps_empty.txt": Case(
        "{file}:1:1: empty file, expected a PPS model ('KEY: [ ... ] #' with KEY one of NAME, "
        "OBSERVATIONS, STATES, ACTIONS, TRANSITIONS)"),
    "pps_empty_successors.txt": Case(
        "{file}:4:22: empty successor set for state 's' and action 'a', expected at least one "
        "state name"),
    "pps_huge_priority.txt": Case(
        "{file}:2:13: priority '99999999999999999999' is too large, expected at most 9 digits"),
    "pps_missing_transition.txt": Case(
        "{file}:2:21: no TRANSITIONS entry for state 't' and action 'a', expected one for "
        "every state and action"),
    "pps_negative_priority.txt": Case(
        "{file}:2:13: expected a non-negative integer priority, found '-1'"),
    "pps_no_initial_state.txt": Case(
        '{file}:2:1: no initial state, expected one STATES entry marked T'),
    "pps_no_states.txt": Case("{file}:1:16: expected an observation name, found ']'"),
    "pps_non_utf8.txt": Case("{file}:2:16: invalid UTF-8 byte 0xff, expected a UTF-8 text file"),
    "pps_nul_byte.txt": Case(
        "{file}:2:22: unknown key '\\x00', expected one of NAME, OBSERVATIONS, STATES, "
        "ACTIONS, TRANSITIONS"),
    "pps_priority_not_number.txt": Case(
        "{file}:2:13: expected a non-negative integer priority, found 'x'"),
    "pps_repeated_section.txt": Case(
        "{file}:5:1: repeated key 'OBSERVATIONS' (first at line 1, column 1), expected "
        "OBSERVATIONS only once"),
    "pps_states_first.txt": Case(
        "{file}:1:1: found STATES before OBSERVATIONS, expected 'OBSERVATIONS: [ ... ] #' "
        "earlier in the file"),
    "pps_superscript_priority.txt": Case(
        "{file}:2:13: expected a non-negative integer priority, found '²'"),
    "pps_truncated.txt": Case(
        "{file}:3:19: expected ',' or ']' after state entry, found end of file"),
    "pps_two_names.txt": Case(
        "{file}:2:1: repeated key 'NAME' (first at line 1, column 1), expected NAME only once"),
    "pps_undefined_action.txt": Case(
        "{file}:4:18: undefined action 'b' in TRANSITIONS (not listed in ACTIONS)"),
    "pps_undefined_observation.txt": Case(
        "{file}:2:15: undeclared observation 'p' of state 's' (not listed in OBSERVATIONS)"),
    "pps_undefined_successor.txt": Case(
        "{file}:4:22: undefined successor state 't' in TRANSITIONS of state 's' and action 'a' "
        "(not listed in STATES)"),
    "pps_unknown_keyword.txt": Case(
        "{file}:5:1: unknown key 'FOO', expected one of NAME, OBSERVATIONS, STATES, ACTIONS, "
        "TRANSITIONS"),
    "prism_bool_assigned_int.prism": Case(
        "{file}:5:19: type error in the update of variable 'o': expected a Boolean value, "
        "found an int expression"),
    "prism_ctmc.prism": Case(
        "{file}:1:1: unsupported model type 'ctmc' (a continuous-time Markov chain), expected "
        "pomdp, mdp or dtmc"),
    "prism_cyclic_formula.prism": Case(
        "{file}:3:1: cyclic dependency in formula 'f' (f -> g -> f)"),
    "prism_double_assigned_int.prism": Case(
        "{file}:6:19: type error in the update of variable 'x': expected an int value, found a "
        "double expression"),
    "prism_duplicate_constant.prism": Case(
        "{file}:4:1: duplicate name 'N': already used for a constant at line 3, column 1"),
    "prism_duplicate_module.prism": Case(
        "{file}:8:1: duplicate module name 'm' (first at line 3, column 1)"),
    "prism_duplicate_variable.prism": Case(
        "{file}:5:3: duplicate name 'x': already used for a variable at line 4, column 3"),
    "prism_empty.prism": Case(
        "{file}:1:1: missing model type, expected 'pomdp', 'mdp' or 'dtmc' at the start of the "
        "file"),
    "prism_empty_range.prism": Case("{file}:4:3: empty range [3..1] for variable 'x'"),
    "prism_huge_literal.prism": Case(
        "{file}:3:15: integer literal '" + "9" * 37 + "...' is too large, expected at most "
        "2147483647"),
    "prism_huge_range_blowup.prism": Case(
        "limit of 1000 states (--max-states) reached by the model's reachable states (1001 "
        "found, 999 expanded) during parse; statistics so far: none",
        extra=("--max-states", "1000"), status=3),
    "prism_inf_probability.prism": Case(
        '{file}:7:3: probability inf of update 1 is not finite in state (x=0, o=false)'),
    "prism_init_out_of_range.prism": Case(
        "{file}:4:19: initial value 5 of variable 'x' is out of its range [0..2]"),
    "prism_int_overflow_expression.prism": Case(
        "{file}:3:15: integer literal '9223372036854775807' is too large, expected at most "
        "2147483647"),
    "prism_modulo_zero.prism": Case(
        '{file}:6:19: mod with non-positive divisor 0 in state (x=0, o=false)'),
    "prism_nan_probability.prism": Case(
        '{file}:7:3: probability nan of update 1 is not finite in state (x=0, o=false)'),
    "prism_negative_probability.prism": Case(
        '{file}:6:3: probability -0.5 of update 2 is negative in state (x=0, o=false)'),
    "prism_non_utf8.prism": Case(
        '{file}:3:30: invalid UTF-8 byte 0xe9, expected a UTF-8 text file'),
    "prism_nul_byte.prism": Case("{file}:1:6: unexpected character U+0000"),
    "prism_observable_mismatch.prism": Case(
        "{file}: states (x=0, o=false) and (x=1, o=false) have the same observation (o=false) "
        "but enable different actions: a vs b (PRISM requires the same actions; the "
        "disabled-to-sink option keeps such models)"),
    "prism_out_of_range_update.prism": Case(
        "{file}:6:3: value 3 of variable 'x' is out of its range [0..2] after an update in "
        "state (x=2, o=false)"),
    "prism_power_blowup.prism": Case(
        "limit of 1000 states (--max-states) reached by the model's reachable states (1001 "
        "found, 955 expanded) during parse; statistics so far: none",
        extra=("--max-states", "1000"), status=3),
    "prism_range_overflow.prism": Case(
        "{file}:4:11: integer literal '99999999999999999999999999999' is too large, expected "
        "at most 2147483647"),
    "prism_pow_overflow.prism": Case("{file}:3:19: arithmetic overflow in 'pow'"),
    "prism_reserved_name.prism": Case(
        "{file}:4:13: expected one of 'const', 'ctmc', 'dtmc', 'formula', 'global', 'label', "
        "'mdp', 'module', 'nondeterministic', 'observable', 'observables', 'pomdp', 'popta', "
        "'probabilistic', 'pta', 'rewards', 'stochastic', end of file, found ':'"),
    "prism_sum_not_one.prism": Case(
        '{file}:6:3: probabilities sum to 0.9, expected 1, in state (x=0, o=false)'),
    "prism_syntax_error.prism": Case("{file}:6:1: expected '&' or ';', found 'endmodule'"),
    "prism_truncated.prism": Case("{file}:5:37: expected an expression, found end of file"),
    "prism_undefined_constant.prism": Case(
        "{file}:3:1: undefined constant 'N' (give it with --const N=...)"),
    "prism_undefined_variable.prism": Case("{file}:6:7: undefined name 'y'"),
    "prism_unknown_observable.prism": Case("{file}:2:13: 'q' in observables is not declared"),
    "prism_unterminated_comment.prism": Case(
        "{file}:3:1: unterminated comment: '/*' without '*/'"),
    "prism_wrong_type_guard.prism": Case(
        '{file}:6:7: expected a Boolean guard, found an int expression'),
    "props_duplicate_name.props": Case(
        '{file}:2:1: duplicate property name "p" (first defined at line 1)'),
    "props_empty.props": Case(
        '{file}: no property in the file, expected one such as Pmax=? [ F "goal" ]'),
    "props_huge_literal.props": Case(
        "{file}:1:14: integer literal '" + "9" * 37 + "...' is too large, expected at most "
        "2147483647"),
    "props_non_utf8.props": Case(
        '{file}:1:18: invalid UTF-8 byte 0xe9, expected a UTF-8 text file'),
    "props_nul_byte.props": Case(
        "{file}:1:22: expected '!=', '&', '*', '+', '-', '/', '<', '<=', '<=>', '=', '=>', "
        "'>', '>=', '?', 'R', 'U', 'W', ']' or '|', found '\\x00'"),
    "props_quantitative_bound.props": Case(
        "{file}:1:1: the probability bound >=0.5 is not supported; almostsure decides whether "
        "some controller wins with probability 1 (use Pmax=? or P>=1)"),
    "props_reward.props": Case(
        '{file}:1:1: R=? needs min or max in a POMDP (as in PRISM and Storm); Rmin=? '
        '[F "delivery"] is read as Pmax>=1 [F "delivery"]'),
    "props_syntax_error.props": Case(
        "{file}:1:22: expected '!=', '&', '*', '+', '-', '/', '<', '<=', '<=>', '=', '=>', "
        "'>', '>=', '?', 'R', 'U', 'W', ']' or '|', found end of input"),
    "props_type_error.props": Case(
        '{file}:1:12: a state formula must be Boolean, but (s + 1) is int'),
    "props_unbalanced_bracket.props": Case("{file}:1:24: expected ')', found ']'"),
    "props_undefined_variable.props": Case(
        "{file}:1:12: unknown name y (variables and constants: s, DOCKED_LRV, AT_MRV_FACING, "
        "SPACE_TO_MRV, AT_LRV_BACK, AT_MRV_BACK, SPACE_TO_LRV, AT_LRV_FACING, DOCKED_MRV, "
        "DELIVERED, BUMP_LRV, BUMP_MRV)"),
    "props_unknown_label.props": Case(
        '{file}:1:12: unknown label "nowhere" (labels: "init", "delivery", "bump", "deadlock")'),
}

N = 5000                                  # nesting depth and chain length of the huge inputs
_HEAD = "pomdp\nobservables o endobservables\nmodule m\n  o : bool init false;\n"
_HOA = 'HOA: v1\nStates: 1\nStart: 0\nAP: 1 "delivery"\n'
GENERATED_TEXT: dict[str, str] = {
    "prism_deep_parentheses.prism": _HEAD + "  [a] " + "(" * N + "y" + ")" * N
    + " -> true;\nendmodule\n",
    "prism_unbalanced_parentheses.prism": _HEAD + "  [a] " + "(" * N + "true" + ")" * (N - 1)
    + " -> true;\nendmodule\n",
    "prism_deep_negation.prism": _HEAD + "  [a] " + "!" * N + "true -> true;\nendmodule\n",
    "prism_long_and.prism": _HEAD + "  [a] " + " & ".join(["o"] * N) + " -> (x'=1);\nendmodule\n",
    "prism_long_name.prism": _HEAD + "  [a] " + "x" * 10**6 + " -> true;\nendmodule\n",
    "prism_very_deep_parentheses.prism": _HEAD + "  [a] " + "(" * 10**5 + "true" + ")" * 10**5
    + " -> true;\nendmodule\n",
    "props_deep_parentheses.props": "Pmax=? [ F " + "(" * N + '"nowhere"' + ")" * N + " ]\n",
    "props_very_deep_parentheses.props": "Pmax=? [ F " + "(" * 10**5 + '"delivery"'
    + ")" * 10**5 + " ]\n",
    "ltl_deep_next.ltl": "X " * N + '"delivery"',
    "ltl_long_or.ltl": " | ".join(['"delivery"'] * N) + ' | "nowhere"',
    "hoa_deep_label.hoa": _HOA + "Acceptance: 1 Inf(0)\n--BODY--\nState: 0\n[" + "(" * N + "t"
    + ")" * N + "] 0 {0}\n--END--\n",
    "hoa_deep_acceptance.hoa": _HOA + "Acceptance: 1 " + "(" * N + "Inf(0)" + ")" * N
    + "\n--BODY--\nState: 0\n[t] 0 {0}\n--END--\n",
    "hoa_long_label.hoa": _HOA + "Acceptance: 1 Inf(0)\n--BODY--\nState: 0\n["
    + "&".join(["0"] * N) + "&1] 0 {0}\n--END--\n",
    "json_deep_nesting.json": "[" * 100_000 + "]" * 100_000,
    "pps_long_line.txt": "OBSERVATIONS: [" + ",".join(f"o{i}" for i in range(100_000))
    + "] #\nSTATES: [{s;1;o;T}] #\n",
    "cassandra_long_line.pomdp": "discount: 0.9\nvalues: reward\nstates: "
    + " ".join(f"s{i}" for i in range(100_000)) + " s1\n",
    "prism_16bit_counter.prism": _HEAD + "  x : [0..65535] init 0;\n  [a] x<65535 -> 0.5:(x'=x+1) "
    "+ 0.5:(x'=x);\n  [a] x=65535 -> (o'=true);\nendmodule\nlabel \"goal\" = o;\n",
    "prism_16bit_observable.prism": _HEAD.replace("observables o", "observables o, x")
    + "  x : [0..65535] init 0;\n  [a] x<65535 -> 0.5:(x'=x+1) + 0.5:(x'=x);\n"
    "  [a] x=65535 -> (o'=true);\nendmodule\nlabel \"goal\" = o;\n",
    "drn_long_line.drn": "@type: POMDP\n@model\nstate 0 {0} init "
    + " ".join(f"l{i}" for i in range(100_000)) + "\n\taction a\n\t\t0 : 0." + "3" * 100_000
    + "\n",
}
GENERATED: dict[str, Case] = {
    "prism_deep_parentheses.prism": Case("{file}:5:7: undefined name 'y'"),
    "prism_unbalanced_parentheses.prism": Case("{file}:5:10011: expected ')', found '->'"),
    "prism_deep_negation.prism": Case(
        "{file}: the model's expressions are nested too deeply for the explicit builder"),
    "prism_long_and.prism": Case(
        "{file}: the model's expressions are nested too deeply for the explicit builder"),
    "prism_long_name.prism": Case("{file}:5:7: undefined name '" + "x" * 196 + "..."),
    "prism_very_deep_parentheses.prism": Case(
        "{file}:5:10007: brackets nested more than 10000 deep, expected a flatter expression"),
    "props_very_deep_parentheses.props": Case(
        "{file}:1:10011: brackets nested more than 10000 deep, expected a flatter expression"),
    "props_deep_parentheses.props": Case(
        '{file}:1:5012: unknown label "nowhere" (labels: "init", "delivery", "bump", '
        '"deadlock")'),
    "ltl_deep_next.ltl": Case("--ltl: the property is nested too deeply"),
    "ltl_long_or.ltl": Case("--ltl: the property is nested too deeply"),
    "hoa_deep_label.hoa": Case(
        '{file}:8:102: label nested more than 100 levels deep, expected a flatter expression'),
    "hoa_deep_acceptance.hoa": Case(
        "{file}:5:115: acceptance condition nested more than 100 levels deep, expected a "
        "flatter expression"),
    "hoa_long_label.hoa": Case(
        "{file}:8:10002: atomic proposition 1 is out of range, expected a number below 1 "
        "('AP:' declares 1)"),
    "json_deep_nesting.json": Case(
        '{file}: invalid JSON: nested too deeply, expected a controller object'),
    "pps_long_line.txt": Case(
        "{file}:2:15: undeclared observation 'o' of state 's' (not listed in OBSERVATIONS)"),
    "cassandra_long_line.pomdp": Case(
        "{file}:3:688899: expected distinct state names, found 's1' again (first at line 3, "
        "column 12)"),
    "prism_16bit_counter.prism": Case(
        "limit of 1000 states (--max-states) reached by the model's reachable states (1001 found, "
        "999 expanded) during parse; statistics so far: none", ("--max-states", "1000"), 3),
    "prism_16bit_observable.prism": Case(
        "limit of 1000 states (--max-states) reached by the model's reachable states (1001 found, "
        "999 expanded) during parse; statistics so far: none", ("--max-states", "1000"), 3),
    "drn_long_line.drn": Case(
        '{file}:4:1: the probabilities of action a of state 0 sum to 0.333333, expected 1'),
}


def arguments(path: Path, out: Path) -> list[str]:
    """The command line for a hostile file, by its extension (module docstring)."""
    outputs = ["--controller", str(out / "c.json"), "--dot", str(out / "c.dot"),
               "--shield", str(out / "s.json"), "--quiet"]
    file, suffix = str(path), path.suffix
    if suffix == ".json":
        return ["verify", str(LEARN), file]
    if suffix == ".txt":
        return ["check", file, *outputs]
    if suffix in (".prism", ".drn"):
        return ["check", file, "--prop", GOAL, *outputs]
    if suffix == ".pomdp":
        return ["check", file, "--target", "s1", *outputs]
    option = {".props": "--props", ".hoa": "--hoa", ".ltl": "--ltl"}[suffix]
    value = path.read_text(encoding="utf-8") if suffix == ".ltl" else file
    return ["check", str(SHUTTLE), option, value, *outputs]


def run_in_process(path: Path, case: Case, out: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Run the command of ``path`` through :func:`main` and compare stderr and the status."""
    status = main([*arguments(path, out), *case.extra])
    captured = capsys.readouterr()
    assert (status, captured.err) == (case.status, case.stderr(path))
    assert list(out.iterdir()) == []                      # no output, not even a partial one


def test_every_corpus_file_has_a_table_entry() -> None:
    assert sorted(p.name for p in BAD.iterdir()) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_corpus_file(name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = BAD / name
    assert path.stat().st_size < MAX_COMMITTED_BYTES
    run_in_process(path, CASES[name], tmp_path, capsys)


@pytest.mark.parametrize("name", sorted(GENERATED))
def test_generated_file(name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "in" / name
    path.parent.mkdir()
    path.write_text(GENERATED_TEXT[name], encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    run_in_process(path, GENERATED[name], out, capsys)


def test_simulate_refuses_bad_controllers(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """``simulate`` reads controllers as ``verify`` does: same errors, nothing run."""
    for name in ("json_unknown_action.json", "json_no_initial.json", "json_no_actions.json"):
        path = BAD / name
        assert main(["simulate", str(LEARN), str(path)]) == 2
        assert capsys.readouterr() == ("", CASES[name].stderr(path))


# ---- real processes: no traceback, bounded time -----------------------------------------------

SUBPROCESS_CASES = ["pps_nul_byte.txt", "prism_huge_range_blowup.prism", "hoa_non_utf8.hoa",
                    "json_huge_integer.json", "prism_deep_negation.prism",
                    "json_deep_nesting.json", "hoa_deep_label.hoa"]


@pytest.mark.parametrize("name", SUBPROCESS_CASES)
def test_subprocess(name: str, tmp_path: Path) -> None:
    case = CASES.get(name) or GENERATED[name]
    path = BAD / name
    if name in GENERATED:
        path = tmp_path / name
        path.write_text(GENERATED_TEXT[name], encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    began = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "almostsure", *arguments(path, out),
                           *case.extra], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert time.perf_counter() - began < 10
    assert "Traceback" not in done.stderr
    assert (done.returncode, done.stdout, done.stderr) == (case.status, "", case.stderr(path))
    assert list(out.iterdir()) == []


# ---- --max-states ------------------------------------------------------------------------------


def test_max_states_refuses_a_huge_prism_model_quickly(capsys: pytest.CaptureFixture[str]) -> None:
    """A counter to 10^9 is refused in bounded time instead of exhausting the memory."""
    began = time.perf_counter()
    assert main(["check", str(BAD / "prism_huge_range_blowup.prism"), "--prop", GOAL,
                 "--max-states", "1000", "--json"]) == 3
    assert time.perf_counter() - began < 5
    assert capsys.readouterr().out == ""


@pytest.mark.parametrize("limit, method, phase", [
    (10, "auto", "the belief supports (11 supports found) during supports"),
    (30, "auto", "the belief-observation product (31 states in 19 observations) during product"),
])
def test_max_states_stops_a_pps_model_in_the_product_phases(
        limit: int, method: str, phase: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(LEARN), "--max-states", str(limit), "--method", method,
                 "--quiet"]) == 3
    err = capsys.readouterr().err
    assert err.startswith(f"almostsure: stopped: limit of {limit} states (--max-states) "
                          f"reached by {phase}; statistics so far: states 7")
    assert err.count("\n") == 1


def test_max_states_above_the_sizes_changes_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(LEARN), "--max-states", "1000", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["verdict"] is True


@pytest.mark.parametrize("value", ["0", "-3", "many"])
def test_max_states_must_be_positive(value: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["check", str(LEARN), "--max-states", value])
    assert exit_info.value.code == 2
    assert f"argument --max-states: expected a positive integer, found '{value}'" in \
        capsys.readouterr().err


# ---- mutation fuzzing of the readers without one elsewhere -------------------------------------

_HOA_TEXT = """HOA: v1
name: "G F a"
States: 2
Start: 0
AP: 2 "a" "b"
acc-name: parity min even 2
Acceptance: 2 Inf(0) | Fin(1)
properties: trans-labels explicit-labels deterministic
--BODY--
State: 0 "s0"
[0&!1] 1 {0}
[!0 | 1] 0 {1}
State: 1
[t] 0
--END--
"""
_DRN_TEXT = """@type: POMDP
@value_type: double
@nr_states
2
@nr_choices
3
@model
state 0 {0} init
\taction a
\t\t0 : 0.5
\t\t1 : 0.5
\taction b
\t\t1 : 1
state 1 {1} goal
\taction a
\t\t1 : 1
"""
_PIECES = list("[]{}()&|!:;,.@\"-+*#0123456789 \n\taAbt") + [
    "\x00", "é", "\r", "state", "action", "init", "State:", "--BODY--", "--END--", "Inf", "Fin",
    "nan", "1e400", "9" * 30, '"next"', '"nodes"', "null", "true", "[[[[", "}}}"]
_EDIT = st.tuples(st.sampled_from(["delete", "insert", "replace"]),
                  st.floats(min_value=0, max_value=1), st.sampled_from(_PIECES))


def _mutate(text: str, edits: list[tuple[str, float, str]]) -> str:
    """Apply the edits (kind, relative position, text) to ``text`` one after another."""
    for kind, where, piece in edits:
        at = min(int(where * len(text)), max(len(text) - 1, 0))
        keep = text[at:] if kind == "insert" else text[at + 1:]
        text = text[:at] + ("" if kind == "delete" else piece) + keep
    return text


def _controller_text() -> str:
    from almostsure.explicit.solver import solve
    controller = solve(read_pps(LEARN)).controller
    return json.dumps(controller_to_json(controller, "learn"), indent=1)


_CONTROLLER_TEXT = _controller_text()


def _parse_controller(text: str, file: str) -> object:
    path = Path(file)
    path.write_text(text, encoding="utf-8")
    return read_controller(path, read_pps(LEARN))


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(["hoa", "drn", "json"]), st.lists(_EDIT, min_size=1, max_size=6))
def test_mutated_input_parses_or_raises_input_error(tmp_path_factory: pytest.TempPathFactory,
                                                    kind: str,
                                                    edits: list[tuple[str, float, str]]) -> None:
    original, parse = {"hoa": (_HOA_TEXT, parse_hoa), "drn": (_DRN_TEXT, parse_drn),
                       "json": (_CONTROLLER_TEXT, _parse_controller)}[kind]
    file = str(tmp_path_factory.mktemp("fuzz") / f"m.{kind}")
    began = time.perf_counter()
    try:
        parse(_mutate(original, edits), file)
    except InputError as err:
        assert "\n" not in str(err) and str(err).startswith(file)
    assert time.perf_counter() - began < 2.0
