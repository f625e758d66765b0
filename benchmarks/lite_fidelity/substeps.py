"""Exclude discretization: the shipped lite at 20/60/120 sub-steps on the oracle gait and L oracle."""
import numpy as np
from multiped_lite import make_env, RobotSpec
from multiped_lite.sim.lite import LiteSimulator
from multiped_lite.policy import TablePolicy, evaluate
for pat, g in (("SLSLSL", [[1, 2, 0, 2, 2, 0], [2, 0, 0, 0, 0, 2]]), ("L", [[0], [2], [1]]), ("LS", [[0, 0], [2, 2]])):
    spec = RobotSpec(pattern=pat); out = []
    for ns in (20, 60, 120):
        env = make_env("lite", spec=spec); env.unwrapped.sim = LiteSimulator(spec, substeps=ns); env.reset()
        out.append(f"{ns}: {evaluate(env, TablePolicy.from_gait(np.array(g), 3)).bl_per_s:+.4f}")
    print(pat, g, "  ".join(out))
