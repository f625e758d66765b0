"""Per-tick cost as in a search: one env, many different gaits evaluated in a row (plans mostly
new). Lite shipped / candidate classes on the 21 class gaits; bullet on the first 5."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, time, numpy as np
sys.path.insert(0, HERE)
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy, evaluate
from agreement_set import cases
gaits = [np.array(c[3]) for c in cases() if c[1] == "SLSLSL" and c[2] == "table"]
def run(env, gs):
    ticks = 0; t = time.perf_counter()
    for g in gs:
        r = evaluate(env, TablePolicy.from_gait(g, 3)); ticks += r.ticks + 12 + 2 * r.period
    return (time.perf_counter() - t) / ticks * 1e3
spec = RobotSpec()
res = {}
for w in ["lite"] + sys.argv[1:] + ["bullet"]:
    if w == "bullet":
        res[w] = run(make_env("bullet", spec=spec), gaits[:5])
    else:
        env = make_env("lite", spec=spec)
        if w != "lite":
            mod, nm = w.split(":"); env.unwrapped.sim = getattr(__import__(mod), nm)(spec); env.reset()
        res[w] = run(env, gaits)
for w, v in res.items():
    print(f"{w:28s} {v:7.3f} ms/tick   bullet/this = {res['bullet'] / v:5.1f}x")
