"""Self-checks for the tutorial notebooks' exercises, with hidden references.

A notebook's check cell calls ``check("05.1", my_formula, net=net_toy)``. The expected
answer never appears in the notebook: each exercise recomputes its truth here, from the
package itself (a vocabulary, a rule base, a replayed gait) or from objects the notebook
passes in, and compares the student's answer with it. Answers are compared leniently:
formulas in either arrow (``→`` or ``->``) and spacing, with the premise in any order;
symbols and words in any case; numbers with a small tolerance; sets in any order.

An unanswered exercise (``None``, ``""``, an empty set) reports "not answered yet" and
computes nothing, so the notebooks run as committed, with the answer cells blank.

>>> check("02.1", set())
02.1 not answered yet: set my_modules
>>> normalize_formula("forall i (output(i)=mid, i=3 -> r)") == normalize_formula(
...     "∀i (i=3, output(i)=mid → r)")
True
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["EXERCISES", "Verdict", "check", "normalize_formula", "verdict"]


@dataclass(frozen=True)
class Verdict:
    """The outcome of a check: ``status`` is "right", "wrong" or "unanswered"."""

    exercise: str
    status: str
    message: str

    def __str__(self) -> str:
        return f"{self.exercise} {self.message}"


@dataclass(frozen=True)
class Exercise:
    """One exercise: the variable the student sets and the judge that knows the truth.

    ``judge(answer, **context)`` returns ``(right, message)``.
    """

    variable: str
    judge: Callable[..., tuple[bool, str]]
    needs: tuple[str, ...] = ()


EXERCISES: dict[str, Exercise] = {}


def _exercise(key: str, variable: str, needs: tuple[str, ...] = ()):
    def register(judge):
        EXERCISES[key] = Exercise(variable, judge, needs)
        return judge

    return register


def _unanswered(answer) -> bool:
    if answer is None:
        return True
    if isinstance(answer, str):
        return not answer.strip()
    if isinstance(answer, set | frozenset | list | dict):
        return not answer
    if isinstance(answer, tuple):
        return not answer or any(_unanswered(a) for a in answer)
    return False


def verdict(exercise: str, answer, **context) -> Verdict:
    """Judge `answer` to `exercise` (e.g. ``"05.1"``); `context` holds the notebook's objects
    the exercise is about (see each exercise's ``needs``)."""
    if exercise not in EXERCISES:
        known = ", ".join(sorted(EXERCISES))
        raise KeyError(f"unknown exercise {exercise!r}; the exercises are {known}")
    ex = EXERCISES[exercise]
    if _unanswered(answer):
        return Verdict(exercise, "unanswered", f"not answered yet: set {ex.variable}")
    missing = [n for n in ex.needs if n not in context]
    if missing:
        raise TypeError(f"check({exercise!r}, ...) needs {', '.join(f'{m}=...' for m in missing)}")
    right, message = ex.judge(answer, **context)
    return Verdict(exercise, "right" if right else "wrong", message)


def check(exercise: str, answer, **context) -> None:
    """Print the verdict on `answer` to `exercise` (see :func:`verdict`)."""
    print(verdict(exercise, answer, **context))


# --- comparing answers ------------------------------------------------------------------


def normalize_formula(text: str) -> tuple[frozenset[str], str, str]:
    """A rule formula as (premise predicates, conclusion, right-hand side), notation-free.

    Accepts ``→``, ``->`` or ``=>``, ``∀i`` or ``forall i`` or nothing, any spacing, and
    the predicates in any order.
    """
    if not isinstance(text, str):
        raise TypeError(
            f"a formula is a string like '∀i (input_1(i)=0, output(i)=up → r)', got {text!r}"
        )
    s = text.replace("->", "→").replace("=>", "→")
    s = re.sub(r"\s+", "", s)
    s = re.sub(r"^(∀i|foralli|Ai)", "", s, flags=re.IGNORECASE)
    if s.startswith("(") and s.endswith(")"):
        s = s[1:-1]
    if s.count("→") != 1:
        raise ValueError(f"a rule formula has one arrow '→' (or '->') before r: {text!r}")
    left, right = s.split("→")
    parts = [p for p in left.split(",") if p]
    outputs = [p for p in parts if p.startswith("output(")]
    if len(outputs) != 1:
        raise ValueError(
            f"a rule formula has one conclusion output(i)=y before the arrow: {text!r}"
        )
    return frozenset(p for p in parts if p != outputs[0]), outputs[0], right


def _word(text) -> str:
    return re.sub(r"[^a-z0-9_]", "", str(text).lower())


def _close(answer, truth: float, rel: float = 1e-6, abs_: float = 1e-12) -> bool:
    try:
        value = float(answer)
    except (TypeError, ValueError):
        return False
    return math.isclose(value, truth, rel_tol=rel, abs_tol=abs_)


def _integer(answer) -> int | None:
    try:
        value = float(answer)
    except (TypeError, ValueError):
        return None
    return int(value) if value.is_integer() else None


# --- notebook 01 ------------------------------------------------------------------------


def _gait_cycles(spec, names=("walk", "reversed", "sweep-no-lift"), n_ticks=16) -> list[dict]:
    """The cycles some named gaits close on the lite model (the environment's own r)."""
    from multiped_lite import make_env
    from multiped_lite.gaits import gait_table

    env = make_env("lite", spec=spec)
    out = []
    for name in names:
        env.reset(seed=0)
        table = gait_table(name, spec)
        for t in range(n_ticks):
            _, _, _, _, info = env.step(table[t % len(table)])
            if info["cycle"] is not None and not info["cycle"]["capped"]:
                out.append(info["cycle"])
    return out


@_exercise("01.1", "paper_reward (a function)")
def _ex_01_1(answer, spec=None):
    from multiped_lite import RobotSpec

    if not callable(answer):
        return False, "paper_reward must be a function (distance_m, first_tick, last_tick) -> r"
    cycles = _gait_cycles(spec or RobotSpec())
    for c in cycles:
        try:
            mine = answer(c["distance_m"], c["first_tick"], c["last_tick"])
        except Exception as e:  # the student's code: report, do not crash the notebook
            return False, (
                f"not yet: your function raised {type(e).__name__}: {e} for ticks "
                f"{c['first_tick']}..{c['last_tick']}"
            )
        if not _close(mine, c["r"], rel=1e-9):
            kind = "an empty step" if c["empty"] else "a cycle"
            return False, (
                f"not yet: for {kind} of ticks {c['first_tick']}..{c['last_tick']} "
                f"(S = {c['distance_m']:.5f} m) your function gives {mine!r}"
            )
    return True, f"right: your reward agrees with the environment's on all {len(cycles)} cycles"


@_exercise("01.2", "my_gait")
def _ex_01_2(answer, spec=None):
    from multiped_lite import RobotSpec, make_env
    from multiped_lite.gaits import GAITS, play

    env = make_env("lite", spec=spec or RobotSpec())
    backward = {n for n in GAITS if play(env, n, cycles=4, seed=0).bl_per_cycle < -1e-3}
    if str(answer).strip().lower() in backward:
        return (
            True,
            "right: its L limbs sweep forward while the body stands on them, so it goes backward",
        )
    if str(answer).strip().lower() not in GAITS:
        return False, f"not yet: {answer!r} is not one of the named gaits {sorted(GAITS)}"
    return False, f"not yet: {answer!r} does not walk backward; look at the signs above"


# --- notebook 02 ------------------------------------------------------------------------


@_exercise("02.1", "my_modules")
def _ex_02_1(answer, pattern="SLSLSL"):
    from multiped_lite.logic import Vocabulary

    voc = Vocabulary(pattern, n_levels=3)
    truth = {j + 1 for j in range(voc.n_neurons) if voc.level_of(j, "forward") is not None}
    try:
        mine = {int(m) for m in answer}
    except (TypeError, ValueError):
        return False, "my_modules must be a set of module numbers, e.g. {1, 2}"
    if mine == truth:
        return True, "right: only L modules have the symbol; for S modules the predicate is false"
    if 0 in mine:
        return False, "not yet: modules are numbered from 1, as in the paper"
    return False, f"not yet: {sorted(mine)} is not it; which module types have `forward`?"


@_exercise("02.2", "my_per_tick and my_last_rewarded", needs=("exp",))
def _ex_02_2(answer, exp):
    per_tick, last_rewarded = answer
    last = exp.tick == exp.tick[-1]
    truth = (int(last.sum()), bool(exp.rewarded[-1]))
    if _integer(per_tick) != truth[0]:
        return False, "not yet: how many records does one tick add? (one per ...)"
    if bool(last_rewarded) != truth[1]:
        return False, "not yet: the number is right; has the last tick's cycle closed yet?"
    return (
        True,
        "right: one record per neuron, and the last tick still waits for its cycle to close",
    )


@_exercise("02.3", "my_count", needs=("exp",))
def _ex_02_3(answer, exp):
    from multiped_lite.logic import InputPredicate, OutputPredicate, Vocabulary

    voc = Vocabulary(exp.pattern or "SLSLSL", n_levels=exp.n_levels or 3)
    symbols = voc.symbol_table[exp.neuron, exp.output]
    m = voc.mask(OutputPredicate("down"), exp.neuron, exp.inputs, symbols)
    m &= voc.mask(InputPredicate(2, 1), exp.neuron, exp.inputs, symbols)
    if _integer(answer) == int(m.sum()):
        return True, f"right: {int(m.sum())} records, all of them of S modules"
    return False, f"not yet: {answer} records is not it; combine two masks with &"


# --- notebook 03 ------------------------------------------------------------------------


def _planted_covered(exp, premise, conclusion):
    from multiped_lite.logic import Vocabulary

    voc = Vocabulary("SLSLSL", n_levels=2, input_sizes=(2, 2))
    cols = exp.columns(rewarded_only=True)
    symbols = voc.symbol_table[cols["neuron"], cols["output"]]
    m = voc.mask(conclusion, cols["neuron"], cols["inputs"], symbols)
    for p in premise:
        m &= voc.mask(p, cols["neuron"], cols["inputs"], symbols)
    return m, cols


@_exercise("03.1", "my_symbol and my_rule_id", needs=("rules",))
def _ex_03_1(answer, rules):
    from multiped_lite.logic import LogicNeuron

    symbol, rule_id = answer
    d = LogicNeuron(5, rules.vocabulary, rules, epsilon=0.0).greedy((0, 1))
    if _word(symbol) != _word(d.symbol):
        return False, f"not yet: module 6 does not send {symbol!r} in phase 0"
    if _integer(rule_id) != d.rule.id:
        return False, "not yet: the symbol is right; which is the most specific rule that applies?"
    return True, f"right: {d}"


@_exercise("03.2", "my_estimate", needs=("exp",))
def _ex_03_2(answer, exp):
    from multiped_lite.logic import InputPredicate, OutputPredicate

    m, cols = _planted_covered(exp, [InputPredicate(1, 1)], OutputPredicate("forward"))
    truth = float(cols["reward"][m].mean())
    if _close(answer, truth):
        return True, f"right: the mean reward of the {int(m.sum())} records the rule covers"
    return False, f"not yet: {answer} is not the mean reward of that rule's records"


@_exercise("03.3", "my_support", needs=("exp",))
def _ex_03_3(answer, exp):
    import numpy as np

    from multiped_lite.logic import InputPredicate, NeuronPredicate, OutputPredicate

    premise = [NeuronPredicate(4), InputPredicate(1, 0)]
    m, cols = _planted_covered(exp, premise, OutputPredicate("back"))
    _, n_c = np.unique(cols["cycle"][m], return_counts=True)
    truth = float(m.sum()) ** 2 / float((n_c.astype(float) ** 2).sum())
    if _close(answer, truth):
        return True, f"right: {int(m.sum())} records are worth {truth:.1f} independent cycles"
    if _integer(answer) == int(m.sum()):
        return False, "not yet: that is the number of records, N; support is N² / Σ n_c²"
    if _integer(answer) == len(n_c):
        return False, "not yet: that counts the cycles; support weighs them by their records"
    return False, f"not yet: {answer} is not N² / Σ n_c² for that rule"


# --- notebook 04 ------------------------------------------------------------------------


@_exercise("04.1", "my_parent", needs=("rules",))
def _ex_04_1(answer, rules):
    from multiped_lite.logic import InputPredicate, NeuronPredicate

    rf = rules.find([NeuronPredicate(4), InputPredicate(1, 1)], "forward")
    if _integer(answer) == rf.parent:
        return True, f"right: #{rf.parent} {rules[rf.parent].formula}"
    return False, f"not yet: #{answer} is not the parent of #{rf.id}"


@_exercise("04.2", "my_expected")
def _ex_04_2(answer, n=200, alpha=0.05):
    try:
        mine = float(answer)
    except (TypeError, ValueError):
        return False, "my_expected must be a number"
    if abs(mine - alpha * n) < 0.5:
        return True, "right: each true null hypothesis is rejected with probability alpha"
    return False, f"not yet: {answer} is off; how often does a calibrated test reject a true null?"


@_exercise("04.3", "my_count")
def _ex_04_3(answer):
    from multiped_lite.logic import SPISearch, Vocabulary
    from multiped_lite.logic.synthetic import planted_experience

    voc = Vocabulary("SLSLSL", n_levels=2, input_sizes=(2, 2))
    exp = planted_experience(n_ticks=1500, random_state=0, extra=0.0)
    n = len(SPISearch(voc).fit(exp).rules_.specific())
    if _integer(answer) == n:
        return True, f"right: {n} module-specific rules without a planted module effect"
    return False, f"not yet: {answer} is not what SPI finds; run the search in a new cell and see"


# --- notebook 05 ------------------------------------------------------------------------


@_exercise("05.1", "my_formula", needs=("net",))
def _ex_05_1(answer, net):
    from multiped_lite.logic import LogicNeuron

    try:
        mine = normalize_formula(answer)
    except (TypeError, ValueError) as e:
        return False, f"not yet: {e}"
    d = LogicNeuron(2, net.vocabulary_, net.rules_, epsilon=0.0).greedy((0,))
    if d.rule is not None and mine == normalize_formula(d.rule.formula):
        return True, "right: a rule specific to module 3, below a general rule"
    accepted = {normalize_formula(r.formula) for r in net.rules_.accepted()}
    if mine in accepted:
        return False, (
            "not yet: that rule was accepted, but it is not the one that decides module 3 "
            "in phase 0: which accepted rule is the most specific one that applies?"
        )
    return False, "not yet: copy the rule from the first-seen list (any arrow, -> or →)"


_SAME_AS_SIBLINGS = {"output", "level", "action", "command", "decision", "move", "reward"}


@_exercise("05.2", "my_reason")
def _ex_05_2(answer):
    w = _word(answer)
    if w in _SAME_AS_SIBLINGS or w.rstrip("s") in _SAME_AS_SIBLINGS:
        return True, "right: no contrast between module 3 and its siblings, so i=3 adds nothing"
    return False, f"not yet: {answer!r}; what do the modules of one type share when they explore?"


@_exercise("05.3", "my_count", needs=("net",))
def _ex_05_3(answer, net):
    n = len(net.rules_.specific())
    if _integer(answer) == n:
        return True, f"right: {n} rules name a module on the healthy robot"
    return False, "not yet: count the rules with i=j in the robot's rule base (predict first!)"


# --- notebook 06 ------------------------------------------------------------------------


def _greedy_speed(net, env_options):
    from multiped_lite import RobotSpec, make_env
    from multiped_lite.policy import evaluate

    spec = RobotSpec(pattern=net.vocabulary_.pattern)
    return evaluate(make_env("lite", spec=spec, **env_options), net.greedy_action), spec


@_exercise("06.1", "my_period", needs=("net", "env_options"))
def _ex_06_1(answer, net, env_options):
    speed, _ = _greedy_speed(net, env_options)
    if _integer(answer) == speed.period:
        return True, f"right: {speed.period} ticks per cycle"
    return False, f"not yet: {answer} ticks is not the period; count until the levels repeat"


@_exercise("06.2", "my_gait", needs=("net", "env_options"))
def _ex_06_2(answer, net, env_options):
    from multiped_lite import make_env
    from multiped_lite.baselines.simple import hand_policy
    from multiped_lite.gaits import GAITS
    from multiped_lite.policy import evaluate

    learned, spec = _greedy_speed(net, env_options)
    env = make_env("lite", spec=spec, **env_options)
    same = {"none"}
    for name in GAITS:
        try:
            hand = evaluate(env, hand_policy(name, spec))
        except ValueError:  # a gait whose module 1 stands still is not an input->output map
            continue
        if hand.period == learned.period and math.isclose(hand.bl_per_s, learned.bl_per_s):
            same = {name}
    if _word(answer) in {_word(s) for s in same}:
        return True, f"right: {answer!r}: the learner found this gait and stayed with it"
    return False, "not yet: compare the learned speed and period with the gaits of notebook 01"


# --- notebook 07 ------------------------------------------------------------------------


@_exercise("07.1", "my_ratio")
def _ex_07_1(answer, spec=None):
    from multiped_lite import RobotSpec, make_env
    from multiped_lite.gaits import play

    spec = spec or RobotSpec()
    bl = {
        sim: play(make_env(sim, spec=spec), "walk", 10, seed=0).bl_per_cycle
        for sim in ("lite", "bullet")
    }
    truth = bl["lite"] / bl["bullet"]
    if _close(answer, truth, rel=1e-3):
        return True, f"right: {truth:.3f}, within the ±25% the agreement tests demand"
    if _close(answer, 1 / truth, rel=1e-3):
        return False, "not yet: that is bullet / lite; the question asks lite / bullet"
    return False, f"not yet: {answer} is not the ratio"


# --- notebook 08 ------------------------------------------------------------------------


@_exercise("08.1", "my_actions", needs=("spec",))
def _ex_08_1(answer, spec):
    truth = spec.n_levels**spec.n_modules
    if _integer(answer) == truth:
        return True, f"right: {truth} joint actions - far too many for a table"
    return False, f"not yet: {answer} is not it"


@_exercise("08.2", "my_ticks")
def _ex_08_2(answer, period=4, eval_cycles=2, lam=16):
    import numpy as np

    from multiped_lite import RobotSpec, make_env
    from multiped_lite.baselines.evolution import play_speed

    spec = RobotSpec()
    env = make_env("lite", spec=spec)
    table = np.zeros((period, spec.n_modules), dtype=int)
    truth = lam * play_speed(env, table, eval_cycles)[1]
    if _integer(answer) == truth:
        return True, f"right: {truth} ticks of robot time per generation, most of it walking badly"
    return False, f"not yet: {answer}; count warm-up and evaluation cycles for every offspring"


# --- notebook 09 ------------------------------------------------------------------------


@_exercise("09.1", "my_symbol")
def _ex_09_1(answer, fault="reverse:4", spec=None):
    import numpy as np

    from multiped_lite import RobotSpec
    from multiped_lite.faults import Fault, fault_table
    from multiped_lite.logic import Vocabulary

    spec = spec or RobotSpec()
    j = Fault.parse(fault).module - 1
    voc = Vocabulary(spec.pattern, spec.n_levels)
    wanted = spec.level_angle_table()[j][voc.level_of(j, "back")]
    level = int(np.argmin(np.abs(fault_table(spec, [fault])[j] - wanted)))
    if _word(answer) == _word(voc.symbol(j, level)):
        return (
            True,
            f"right: under {fault} module {j + 1}'s '{voc.symbol(j, level)}' is the others' 'back'",
        )
    return False, f"not yet: {answer!r}; where does a reversed motor drive the limb?"


@_exercise("09.2", "my_fraction")
def _ex_09_2(answer, fault="reverse:4", spec=None):
    from multiped_lite import RobotSpec, make_env
    from multiped_lite.gaits import play

    spec = spec or RobotSpec()
    healthy, faulty = (
        play(make_env("lite", spec=spec, faults=f), "walk", 10, seed=0).bl_per_cycle
        for f in ([], [fault])
    )
    truth = faulty / healthy
    if _close(answer, truth, rel=1e-3):
        return True, f"right: the walk keeps {truth:.2f} of its healthy speed under {fault}"
    if _close(answer, 1 - truth, rel=1e-3):
        return False, "not yet: that is the fraction lost; the question asks the fraction kept"
    return False, f"not yet: {answer} is not the faulty speed over the healthy one"
