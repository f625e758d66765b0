"""Quick speeds of a few gaits on lite, a candidate lite class, and (cached) bullet."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, json, time, numpy as np
sys.path.insert(0, HERE)
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy, evaluate
from multiped_lite.gaits import play
CASES = [("SLSLSL", "oracle6", [[1, 2, 0, 2, 2, 0], [2, 0, 0, 0, 0, 2]]),
         ("L", "L-oracle", [[0], [2], [1]]),
         ("LS", "LS-walk", "walk"), ("SL", "SL-walk", "walk"), ("SLSLSL", "walk6", "walk"),
         ("SLSLSL", "two-tick", [[1, 2, 1, 2, 1, 2], [2, 0, 2, 0, 2, 0]])]
def speed(env, g):
    if isinstance(g, str):
        return play(env, g, 10).bl_per_s
    return evaluate(env, TablePolicy.from_gait(np.array(g), 3)).bl_per_s
def lite_env(cls, pat):
    spec = RobotSpec(pattern=pat); env = make_env("lite", spec=spec)
    if cls is not None:
        env.unwrapped.sim = cls(spec); env.reset()
    return env
if __name__ == "__main__":
    mod, name = sys.argv[1].split(":")
    cls = getattr(__import__(mod), name)
    try: ref = json.load(open(HERE + "/quick_bullet.json"))
    except FileNotFoundError:
        ref = {lab: speed(make_env("bullet", spec=RobotSpec(pattern=p)), g) for p, lab, g in CASES}
        json.dump(ref, open(HERE + "/quick_bullet.json", "w"))
    for p, lab, g in CASES:
        a = speed(lite_env(None, p), g); t = time.perf_counter(); b = speed(lite_env(cls, p), g)
        print(f"{lab:10s} lite {a:+.4f}  new {b:+.4f}  bullet {ref[lab]:+.4f}   ({time.perf_counter()-t:.2f}s)")
