"""The lite model against the 3D reference (PyBullet).

Two sets. The 17 listed open-loop gait tables (`gait_set`: the named gaits, amplitude
variants that use the middle levels, phase-shifted gaits, random S/L gaits from a fixed
seed) run 20 cycles on both models, for the default robot and for SLSLSLSL. The CI slice of
issue 15's agreement set (``benchmarks/agreement.py``, plan `CI`) on the default robot: the
stored tops (each model's shipped or cached oracle file: its gait and candidates), the
type-shared ceilings, 20 random policies of the class and the listed gaits, measured as the
oracle measures and checked against the issue's targets. Each set is measured once per
session (module-scoped fixtures).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import spearmanr

from multiped_lite import RobotSpec, make_env
from multiped_lite.gaits import play


def _load_agreement():
    """``benchmarks/agreement.py``, the agreement set and its targets."""
    name = "benchmarks_agreement"
    if name not in sys.modules:
        path = Path(__file__).resolve().parents[1] / "benchmarks" / "agreement.py"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # (dataclasses look their module up there)
        spec.loader.exec_module(module)
    return sys.modules[name]


agreement = _load_agreement()
gait_set = agreement.gait_set  # the 17 listed gaits

CYCLES = 20
ROBOTS = ("SLSLSL", "SLSLSLSL")
# |distance per cycle| below this counts as standing still (0.5% of a 0.6 m body length)
STILL_BL = 0.005
# "walks forward" for the +-25 % check: at least 1% of a body length per cycle; slower
# forward gaits are differences of +-25 mm strokes and get an absolute bound instead
FORWARD_BL = 0.01
ABS_TOL_BL = 0.005


def _run(sim: str, pattern: str) -> dict[str, dict]:
    spec = RobotSpec(pattern=pattern)
    env = make_env(sim, spec=spec)
    out = {}
    try:
        for g in gait_set():
            run = play(env, g, CYCLES)
            out[g.name] = {
                "bl_per_cycle": run.bl_per_cycle,
                "m_per_cycle": run.forward_m / CYCLES,
                "bl_per_s": run.bl_per_s,
                "yaw_deg": run.yaw_deg,
            }
    finally:
        env.close()
    return out


@pytest.fixture(scope="module", params=ROBOTS)
def results(request):
    pattern = request.param
    return pattern, _run("lite", pattern), _run("bullet", pattern)


def _sign(bl: float) -> int:
    return 0 if abs(bl) < STILL_BL else int(np.sign(bl))


def test_set_is_large_enough():
    names = [g.name for g in gait_set()]
    assert len(names) >= 12 and len(set(names)) == len(names)


def test_sign_of_forward_motion_agrees(results):
    pattern, lite, ref = results
    bad = {
        k: (round(lite[k]["bl_per_cycle"], 4), round(ref[k]["bl_per_cycle"], 4))
        for k in ref
        if _sign(lite[k]["bl_per_cycle"]) != _sign(ref[k]["bl_per_cycle"])
    }
    assert not bad, f"{pattern}: sign disagrees (lite, 3D BL/cycle): {bad}"


def test_walk_walks_and_no_lift_does_not(results):
    _, lite, ref = results
    for r in (lite, ref):
        assert r["walk"]["bl_per_cycle"] > 0.05
        assert r["reversed"]["bl_per_cycle"] < -0.05
        assert abs(r["sweep-no-lift"]["bl_per_cycle"]) < STILL_BL
        assert abs(r["walk-mid-lift"]["bl_per_cycle"]) < STILL_BL  # S mid does not lift
        assert abs(r["stand"]["bl_per_cycle"]) < 1e-4


def test_speed_rank_correlation(results):
    pattern, lite, ref = results
    names = list(ref)
    rho = spearmanr([lite[k]["bl_per_s"] for k in names], [ref[k]["bl_per_s"] for k in names])
    assert rho.statistic >= 0.9, f"{pattern}: Spearman {rho.statistic:.3f}"


def test_forward_distance_per_cycle_within_25_percent(results):
    pattern, lite, ref = results
    for k in ref:
        d3, dl = ref[k]["bl_per_cycle"], lite[k]["bl_per_cycle"]
        if d3 >= FORWARD_BL:
            assert 0.75 * d3 <= dl <= 1.25 * d3, f"{pattern} {k}: lite {dl:.4f} vs 3D {d3:.4f}"
        elif d3 > 0:
            assert abs(dl - d3) <= ABS_TOL_BL, f"{pattern} {k}: lite {dl:.4f} vs 3D {d3:.4f}"


def test_yaw_stays_small(results):
    pattern, lite, ref = results
    for r, sim in ((lite, "lite"), (ref, "bullet")):
        worst = max(r, key=lambda k: abs(r[k]["yaw_deg"]))
        assert abs(r[worst]["yaw_deg"]) < 2.0, f"{pattern} {sim} {worst}: {r[worst]['yaw_deg']}"


def test_fastest_lite_gait_transfers(results):
    pattern, lite, ref = results
    best_lite = max(lite, key=lambda k: lite[k]["bl_per_s"])
    best_ref = max(ref, key=lambda k: ref[k]["bl_per_s"])
    assert ref[best_lite]["bl_per_s"] >= 0.8 * ref[best_ref]["bl_per_s"], (
        f"{pattern}: fastest on lite {best_lite} makes {ref[best_lite]['bl_per_s']:.4f} BL/s "
        f"in 3D; the 3D best {best_ref} makes {ref[best_ref]['bl_per_s']:.4f}"
    )


# --- the CI slice of issue 15's agreement set (benchmarks/agreement.py, plan CI) -----------
ISSUE = "issue 15 part 3: lite model not fixed yet"


@pytest.fixture(scope="module")
def ci():
    """The CI slice on the default robot (58 gaits), measured on both models."""
    return agreement.run(agreement.CI, jobs=1, progress=False)


def _target(doc: dict, start: str) -> dict:
    return next(t for t in doc["targets"] if t["target"].startswith(start))


def _oracles(doc: dict) -> dict:
    """Both oracles of the default robot, or a failure naming the missing one (not an
    xfail: `raises=AssertionError` below lets this through as a failure)."""
    info = doc["robots"]["SLSLSL"]
    if set(info["oracle"]) != set(agreement.SIMS):
        pytest.fail(
            "an oracle of SLSLSL is not shipped or cached with the current search settings: "
            + "; ".join(info["notes"])
            + " (python benchmarks/oracle_search.py search --only SLSLSL ships it)"
        )
    return info["oracle"]


def test_ci_slice_holds_the_tops_ceilings_random_and_listed_gaits(ci):
    _oracles(ci)
    names = [n for c in ci["cases"] for n in c["names"]]
    for group in ("lite top", "3D top"):
        tops = [n for n in names if n.startswith(f"{group}: ")]
        assert f"{group}: oracle" in tops and len(tops) >= 6, (group, tops)
    ceilings = {n for n in names if n.startswith("ceiling: ")}
    assert ceilings == {
        f"ceiling: {m} type-shared{extra}"
        for m in ("lite", "3D")
        for extra in ("", ", module 1 in S")
    }, ceilings
    assert sum(n.startswith("random: ") for n in names) == agreement.CI_RANDOM
    assert sum(n.startswith("listed: ") for n in names) == len(gait_set()) == 17
    assert all(c["lite_bl_per_s"] is not None and c["bullet_bl_per_s"] is not None
               for c in ci["cases"])  # fmt: skip


def test_ci_stored_speeds_are_reproduced(ci):
    # every stored top and ceiling walks at its stored speed on the model that stored it
    assert ci["stored_mismatch_bl_per_s"] <= 1e-9, ci["stored_mismatch_bl_per_s"]


def test_random_policies_are_of_the_class_and_seeded():
    a, b = agreement.random_gaits("SLSLSL", 5), agreement.random_gaits("SLSLSL", 5)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert len({str(x.tolist()) for x in a}) == 5
    for g in a:
        agreement.TablePolicy.from_gait(g, 3)  # raises outside the class
        assert 2 <= len(g) <= agreement.RANDOM_MAX_PERIOD


def test_targets_judge_a_planted_set():
    # two fast gaits, one 30% overrated; a sign flip; the oracles two different gaits
    cases = agreement.CaseSet()
    planted = [([[0], [2]], 0.10, 0.10), ([[1], [2]], 0.13, 0.10), ([[2], [0]], 0.01, -0.02)]
    for gait, lite, bullet in planted:
        cases.add("L", "planted", str(gait), gait).speed.update(lite=lite, bullet=bullet)
    robots = {"L": {"oracle": {"lite": {"gait": [[1], [2]], "bl_per_s": 0.13},
                               "bullet": {"gait": [[0], [2]], "bl_per_s": 0.10}},
                    "notes": []}}  # fmt: skip
    t = {x["target"].split(" ")[0]: x for x in agreement.targets(cases, robots)}
    assert (t["every"]["met"], t["every"]["within"], t["every"]["n"]) == (False, 1, 2)
    assert t["every"]["worst_relative"] == pytest.approx(0.3)
    assert (t["sign"]["met"], t["sign"]["disagreements"]) == (False, 1)
    transfer, oracles = agreement.oracle_targets(cases, robots)
    assert transfer["met"] and transfer["fraction"] == pytest.approx(1.0)
    assert not oracles["met"] and oracles["gap"]["lite"] == pytest.approx(0.3 / 1.3)


def _xfail(measured: str):
    """Not met today (`measured`): a strict xfail, so CI fails the day it passes. A missing
    oracle is a failure (`pytest.fail`), not an expected one."""
    return pytest.mark.xfail(strict=True, raises=AssertionError, reason=f"{measured}; {ISSUE}")


@pytest.mark.parametrize(
    ("target", "needs_oracles"),
    [
        pytest.param(
            "every gait faster",
            True,
            marks=_xfail("measured 19/28 fast gaits within +-20% (lite oracle gait +58%)"),
            id="fast-gaits-within-20-percent",
        ),
        pytest.param("Spearman", False, id="spearman-at-least-0.9"),
        pytest.param(
            "sign agreement",
            False,
            marks=_xfail("measured 7 of 58 gaits disagree in sign (random policies near 0)"),
            id="signs-agree",
        ),
        pytest.param(
            "SLSLSL: the lite oracle's gait",
            True,
            marks=_xfail("measured 74% (0.0943 of 0.1272 BL/s in 3D)"),
            id="lite-oracle-gait-90-percent-of-3d-oracle",
        ),
        pytest.param(
            "SLSLSL: the two oracles",
            True,
            marks=_xfail("measured 21% apart on lite, 26% in 3D"),
            id="oracles-within-5-percent",
        ),
    ],
)
def test_ci_target(ci, target, needs_oracles):
    if needs_oracles:
        _oracles(ci)
    t = _target(ci, target)
    assert t["met"], f"{t['target']}: {t['value']}; {t['detail']}"
