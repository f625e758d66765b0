"""Per tick, both models: forward dx (mm), body z (mm), pitch (deg, nose-down +), roll (bullet).
usage: tick_compare.py PATTERN GAIT_JSON TICKS [--open]   (closed loop via TablePolicy, from reset)"""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, json, math, numpy as np
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy
pat, gait, ticks = sys.argv[1], np.array(json.loads(sys.argv[2])), int(sys.argv[3])
sys.path.insert(0, HERE)
cls = None
if len(sys.argv) > 4:
    mod, nm = sys.argv[4].split(":"); cls = getattr(__import__(mod), nm)
spec = RobotSpec(pattern=pat)
pi = TablePolicy.from_gait(gait, 3)
rows = {}
for simname in ("lite", "bullet"):
    env = make_env(simname, spec=spec)
    if simname == "lite" and cls is not None:
        env.unwrapped.sim = cls(spec); env.reset()
    sim = env.unwrapped.sim
    obs, info = env.reset(); f0 = 0.0; out = []
    for t in range(ticks):
        a = pi(obs); obs, _, _, _, info = env.step(a)
        p = sim.body_pose()
        if simname == "bullet":
            _, q = sim._client.getBasePositionAndOrientation(sim._robot)
            r, pt, y = sim._client.getEulerFromQuaternion(q); pt = math.degrees(pt); r = math.degrees(r)
        else:
            pt = math.degrees(sim._th) if hasattr(sim, "_th") else math.degrees(math.atan(sim._g1))
            r = 0.0
        out.append((a.tolist(), (info["forward_m"] - f0) * 1e3, p.z * 1e3, pt, r, info["forward_m"]))
        f0 = info["forward_m"]
    rows[simname] = out
print(f"{pat} gait {gait.tolist()}  (pitch: + = nose down)")
print("tick action      | lite dx   z   pitch | bullet dx   z   pitch roll | cum lite cum bullet")
for t in range(ticks):
    a, dl, zl, pl, _, cl = rows["lite"][t]; _, db, zb, pb, rb, cb = rows["bullet"][t]
    print(f"{t:3d} {str(a):14s}| {dl:+7.2f} {zl:5.1f} {pl:+6.1f} | {db:+7.2f} {zb:5.1f} {pb:+6.1f} {rb:+5.1f} | {cl*1e3:+8.1f} {cb*1e3:+8.1f}")
