"""The lite oracle search (max_period=2) run on a candidate lite class; its best gaits in 3D."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, json, time, numpy as np
sys.path.insert(0, HERE)
from multiped_lite import make_env, RobotSpec
from multiped_lite.baselines.oracle import search
from multiped_lite.policy import TablePolicy, evaluate
mod, nm = sys.argv[1].split(":"); cls = getattr(__import__(mod), nm)
spec = RobotSpec(); env = make_env("lite", spec=spec); env.unwrapped.sim = cls(spec); env.reset()
t = time.time(); o = search(env, max_period=2); el = time.time() - t
print(f"search {el:.0f}s, {o.evaluations} evaluations; oracle {o.bl_per_s:.4f} BL/s gait {o.gait}")
b = make_env("bullet", spec=spec)
best3d = evaluate(b, TablePolicy.from_gait(np.array(o.gait), 3)).bl_per_s
print(f"  oracle gait in 3D: {best3d:.4f}")
rows = [(o.bl_per_s, o.gait, best3d)]
for c in o.candidates[:5]:
    v3 = evaluate(b, TablePolicy.from_gait(np.array(c["gait"]), 3)).bl_per_s
    print(f"  typed candidate lite {c['bl_per_s']:.4f}  3D {v3:.4f}  {c['gait']}")
    rows.append((c["bl_per_s"], c["gait"], v3))
json.dump(rows, open(f"{HERE}/new_oracle_{nm}.json", "w"))
