import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, numpy as np
sys.path.insert(0, HERE)
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy, rollout
from fastslip import FastSlipLite
G = np.array([[1, 2, 0, 2, 2, 0], [2, 0, 0, 0, 0, 2]])
outs = []
for k in range(2):
    spec = RobotSpec(); env = make_env("lite", spec=spec); env.unwrapped.sim = FastSlipLite(spec); env.reset()
    _, fw, _ = rollout(env, TablePolicy.from_gait(G, 3), 60); outs.append(fw)
    _, fw2, _ = rollout(env, TablePolicy.from_gait(G, 3), 60); outs.append(fw2)  # same env, after reset
print("bitwise identical across envs and resets:", all(np.array_equal(outs[0], o) for o in outs), outs[0][-1])
