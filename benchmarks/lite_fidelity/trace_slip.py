"""Per sub-step record of FastSlipLite on a gait after warm-up: dx, loads, pitch, pitch slip of the loaded points."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, json, math, numpy as np
sys.path.insert(0, HERE)
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy
from multiped_lite.sim import lite as L
from fastslip import FastSlipLite
np.set_printoptions(precision=2, suppress=True, linewidth=200)

class Rec(FastSlipLite):
    rec = None
    def _run_plan(self, plan):
        if self.rec is None:
            return super()._run_plan(plan)
        orig = L._cp.cpSpaceStep
        x0 = [self._pose2()[0]]
        steps = []
        def stepper(space, dt):
            orig(space, dt); steps.append(self._pose2()[0])
        import fastslip
        fastslip._cp = type("cp", (), {k: getattr(L._cp, k) for k in dir(L._cp) if not k.startswith("__")})
        fastslip._cp.cpSpaceStep = staticmethod(stepper)
        try:
            super()._run_plan(plan)
        finally:
            fastslip._cp = L._cp
        self.rec.append((plan, x0[0], steps))

pat, gait = sys.argv[1], json.loads(sys.argv[2])
spec = RobotSpec(pattern=pat); env = make_env("lite", spec=spec); env.unwrapped.sim = sim = Rec(spec); env.reset()
pi = TablePolicy.from_gait(np.array(gait), 3); obs, _ = env.reset()
for _ in range(12): obs, *_ = env.step(pi(obs))
sim.rec = []; sim._plans.clear()
for t in range(len(gait)):
    a = pi(obs); obs, *_ = env.step(a)
for plan, x0, steps in sim.rec:
    print(f"tick dx {1e3*(steps[-1]-x0) if steps else 0:+.2f} mm, stepped {len(steps)} sub-steps")
    for j in range(len(plan.drive)):
        print(f"  {j:2d} th {math.degrees(plan.sub_th[j]):+5.2f} w {plan.sub_w[j]:+6.2f} loads {np.round(plan.sub_loads[j],1)} slip(mm/s) {np.round(np.array(plan.u_pitch[j])*1e3,0)} drive {plan.drive[j]}")
