"""The lite model against the 3D reference (PyBullet) on a set of open-loop gait tables.

The set: the named gaits, amplitude variants that use the middle levels, phase-shifted
gaits (L column shifted against the S column), and random S/L gaits from a fixed seed. Each
runs 20 cycles on both models, for the default robot and for SLSLSLSL; every gait is
computed once per session (module-scoped fixture).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import spearmanr

from multiped_lite import RobotSpec, make_env
from multiped_lite.gaits import GAITS, Gait, play

CYCLES = 20
ROBOTS = ("SLSLSL", "SLSLSLSL")
# |distance per cycle| below this counts as standing still (0.5% of a 0.6 m body length)
STILL_BL = 0.005
# "walks forward" for the +-25 % check: at least 1% of a body length per cycle; slower
# forward gaits are differences of +-25 mm strokes and get an absolute bound instead
FORWARD_BL = 0.01
ABS_TOL_BL = 0.005


def gait_set() -> list[Gait]:
    """The reference set of open-loop gaits (17 of them)."""
    gaits = [GAITS[k] for k in ("walk", "sweep-no-lift", "reversed", "stand")]
    gaits += [
        # amplitude variants, middle levels
        Gait("walk-mid-lift", s=(0, 0.5, 0.5, 0), l=(1, 1, 0, 0)),  # S mid: no lift
        Gait("walk-half-back", s=(0, 1, 1, 0), l=(1, 1, 0.5, 0.5)),
        Gait("walk-half-front", s=(0, 1, 1, 0), l=(0.5, 0.5, 0, 0)),
        Gait("walk-mid-push", s=(0.5, 1, 1, 0.5), l=(1, 1, 0, 0)),
        Gait("reversed-mid", s=(0, 1, 1, 0), l=(0.5, 0.5, 1, 1)),
        # two-tick gaits: S and L move together (DESIGN §3's best learned gait first)
        Gait("two-tick", s=(0.5, 1), l=(1, 0)),
        Gait("two-tick-up", s=(0, 1), l=(1, 0)),
        # phase shifts of the walk's L column against its S column
        Gait("walk-l-early", s=(0, 1, 1, 0), l=(1, 0, 0, 1)),
        Gait("walk-l-late", s=(0, 1, 1, 0), l=(0, 1, 1, 0)),
    ]
    rng = np.random.default_rng(2024)
    for k in range(4):
        s = tuple(float(v) for v in rng.choice([0.0, 0.5, 1.0], 4))
        lv = tuple(float(v) for v in rng.choice([0.0, 0.5, 1.0], 4))
        gaits.append(Gait(f"random-{k}", s=s, l=lv))
    return gaits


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


@pytest.mark.xfail(
    strict=True,
    reason="known gap: the lite oracle's 2-tick per-module gait walks 0.149 BL/s on lite but "
    "0.094 in PyBullet (58% apart); the agreement set above holds, this gait does not",
)
def test_the_lite_oracle_gait_agrees_with_3d():
    from multiped_lite.policy import TablePolicy, evaluate

    gait = np.array([[1, 2, 0, 2, 2, 0], [2, 0, 0, 0, 0, 2]])  # lite oracle, default robot
    pi = TablePolicy.from_gait(gait, 3)
    lite = evaluate(make_env("lite"), pi).bl_per_s
    bullet = evaluate(make_env("bullet"), pi).bl_per_s
    assert bullet > 0 and abs(lite - bullet) <= 0.25 * bullet, (lite, bullet)
