import time, numpy as np
from multiped_lite import make_env, RobotSpec
from multiped_lite.baselines.oracle import oracle
from multiped_lite.policy import TablePolicy, evaluate
from multiped_lite.gaits import gait_table, play
for pat in ("L", "LS", "SL"):
    spec = RobotSpec(pattern=pat)
    t = time.time()
    o = oracle("lite", spec, max_period=2)
    print(pat, "lite oracle(max_period=2)", round(o.bl_per_s, 4), o.gait, f"{time.time()-t:.1f}s")
    pi = o.policy(3)
    b = evaluate(make_env("bullet", spec=spec), pi).bl_per_s
    print("   same gait on bullet", round(b, 4))
    for sim in ("lite", "bullet"):
        r = play(make_env(sim, spec=spec), "walk", 10)
        print(f"   walk {sim}: {r.bl_per_s:+.4f} BL/s  walk table {gait_table('walk', spec).tolist()}")
