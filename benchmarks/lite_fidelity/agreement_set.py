"""The agreement set of the brief, both models: bullet computed once (bullet_ref.json), lite per class.

usage: agreement_set.py bullet            -> writes bullet_ref.json
       agreement_set.py lite [mod:Class]  -> lite speeds (shipped or the class), metrics vs bullet
"""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, json, time, numpy as np
sys.path.insert(0, HERE); sys.path.insert(0, HERE + "/../../tests")
from scipy.stats import spearmanr
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy, evaluate
from multiped_lite.gaits import play
from multiped_lite.baselines.oracle import module1_cycles
from test_agreement import gait_set

ORACLE3D = 0.1151  # README / issue: the 3D oracle of the default robot


def cases():
    out = [("oracle6", "SLSLSL", "table", [[1, 2, 0, 2, 2, 0], [2, 0, 0, 0, 0, 2]])]
    for pat in ("SLSLSL", "SLSLSLSL"):
        for g in gait_set():
            out.append((f"{pat}/{g.name}", pat, "gait", g.name))
    out += [("L/oracle", "L", "table", [[0], [2], [1]]), ("L/oracle2", "L", "table", [[0], [1]]),
            ("L/walk", "L", "gait", "walk"),
            ("LS/walk", "LS", "gait", "walk"), ("LS/oracle2", "LS", "table", [[0, 0], [2, 2]]),
            ("SL/walk", "SL", "gait", "walk"), ("SL/oracle2", "SL", "table", [[0, 0], [2, 2]]),
            ("SLS/walk", "SLS", "gait", "walk"), ("LSL/walk", "LSL", "gait", "walk")]
    rng = np.random.default_rng(15)
    cyc = [c for c in module1_cycles(3, 4) if len(c) > 1]
    for k in range(20):
        c = cyc[rng.integers(len(cyc))]
        g = rng.integers(0, 3, (len(c), 6)); g[:, 0] = c
        out.append((f"random-{k}", "SLSLSL", "table", g.tolist()))
    return out


def gait_obj(name):
    return {g.name: g for g in gait_set()}[name]


def speed(env, kind, g):
    if kind == "gait":
        from multiped_lite.gaits import GAITS
        return play(env, GAITS.get(g) or gait_obj(g), 20).bl_per_s
    return evaluate(env, TablePolicy.from_gait(np.array(g), 3)).bl_per_s


def lite_env(cls, pat):
    spec = RobotSpec(pattern=pat); env = make_env("lite", spec=spec)
    if cls is not None:
        env.unwrapped.sim = cls(spec); env.reset()
    return env


def metrics(lite, ref, names):
    a = np.array([lite[k] for k in names]); b = np.array([ref[k] for k in names])
    rho = spearmanr(a, b).statistic
    sg = lambda v: np.where(np.abs(v) < 0.005 / 1.0 * 0 + 1e-3, 0, np.sign(v))
    sign_bad = [k for k in names if sg(np.array(lite[k])) != sg(np.array(ref[k]))]
    fast = [k for k in names if ref[k] >= 0.3 * ORACLE3D]
    rel = {k: lite[k] / ref[k] - 1 for k in fast}
    return rho, sign_bad, rel


if __name__ == "__main__":
    C = cases()
    if sys.argv[1] == "bullet":
        ref = {}
        t = time.time()
        for name, pat, kind, g in C:
            ref[name] = speed(make_env("bullet", spec=RobotSpec(pattern=pat)), kind, g)
        json.dump({"ref": ref, "cases": C, "s": time.time() - t}, open(HERE + "/bullet_ref.json", "w"), indent=1)
        print("done", time.time() - t)
        sys.exit()
    cls = None; label = "shipped"
    if len(sys.argv) > 2:
        mod, nm = sys.argv[2].split(":"); cls = getattr(__import__(mod), nm); label = sys.argv[2]
    ref = json.load(open(HERE + "/bullet_ref.json"))["ref"]
    lite = {}; t = time.time()
    for name, pat, kind, g in C:
        lite[name] = speed(lite_env(cls, pat), kind, g)
    el = time.time() - t
    json.dump(lite, open(f"{HERE}/lite_{label.replace(':', '_')}.json", "w"), indent=1)
    print(f"== {label}  ({el:.1f}s)")
    for name, *_ in C:
        r = ref[name]; l = lite[name]
        flag = "" if r < 0.3 * ORACLE3D else f"  rel {l / r - 1:+.0%}"
        print(f"  {name:30s} lite {l:+.4f}  3D {r:+.4f}{flag}")
    groups = {"all": [c[0] for c in C], "17x2": [c[0] for c in C if c[1] in ("SLSLSL", "SLSLSLSL") and c[2] == "gait"],
              "random20": [c[0] for c in C if c[0].startswith("random")],
              "small": [c[0] for c in C if len(c[1]) <= 3]}
    for gname, names in groups.items():
        rho, bad, rel = metrics(lite, ref, names)
        worst = max(rel.items(), key=lambda kv: abs(kv[1])) if rel else None
        within = sum(abs(v) <= 0.2 for v in rel.values())
        print(f" {gname:9s} n={len(names):3d} Spearman {rho:.3f}  sign disagreements {len(bad)} {bad[:6]}  "
              f"fast gaits within 20%: {within}/{len(rel)}  worst {worst[0] if worst else ''} {worst[1] if worst else 0:+.0%}")
