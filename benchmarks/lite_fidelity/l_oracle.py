import time, numpy as np
from multiped_lite import make_env, RobotSpec
from multiped_lite.baselines.oracle import oracle
from multiped_lite.policy import TablePolicy, evaluate, rollout
spec = RobotSpec(pattern="L")
t = time.time(); o = oracle("lite", spec); print("L oracle", o.bl_per_s, o.gait, f"{time.time()-t:.1f}s")
pi = o.policy(3)
for sim in ("lite", "bullet"):
    lv, fw, _ = rollout(make_env(sim, spec=spec), pi, 120)
    print(sim, "forward after 120 ticks", round(fw[-1], 4), "speed", evaluate(make_env(sim, spec=spec), pi).bl_per_s)
