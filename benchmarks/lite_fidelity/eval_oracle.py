import time, numpy as np
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy, evaluate
G = np.array([[1, 2, 0, 2, 2, 0], [2, 0, 0, 0, 0, 2]])
pi = TablePolicy.from_gait(G, 3)
for sim in ("lite", "bullet"):
    env = make_env(sim)
    t = time.perf_counter(); r = evaluate(env, pi); dt = time.perf_counter() - t
    print(sim, r, f"{dt:.2f}s")
