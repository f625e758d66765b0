"""Is the 3D reference itself converged on these gaits? Solver iterations, CFM, physics rate."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, json, numpy as np
sys.path.insert(0, HERE)
import multiped_lite.sim.bullet as B
from multiped_lite import make_env, RobotSpec
from quick import CASES, speed

def make_cls(iters=50, cfm=1e-6, hz=240):
    class SB(B.BulletSimulator):
        def __init__(self, spec, **kw):
            B.PHYSICS_HZ = hz
            super().__init__(spec, **kw)
            B.PHYSICS_HZ = 240
        def reset(self, seed=None):
            pb, c = self._p, self._client
            c.resetSimulation(); c.setGravity(0, 0, -9.81)
            c.setPhysicsEngineParameter(fixedTimeStep=1.0 / hz, numSolverIterations=iters,
                constraintSolverType=pb.CONSTRAINT_SOLVER_LCP_DANTZIG, globalCFM=cfm, deterministicOverlappingPairs=1)
            plane = c.createCollisionShape(pb.GEOM_PLANE); ground = c.createMultiBody(0, plane)
            c.changeDynamics(ground, -1, lateralFriction=1.0)
            self._robot = self._build(); self._targets = self.level_table[:, 0].copy()
            for m, j in enumerate(self._joint_ids): c.resetJointState(self._robot, j, float(self._targets[m // 2]))
            self._drive(self._targets)
            for _ in range(round(B.SETTLE_S * hz)): c.stepSimulation()
    return SB
for label, kw in (("default", {}), ("iters200", dict(iters=200)), ("cfm1e-4", dict(cfm=1e-4)), ("480Hz", dict(hz=480))):
    cls = make_cls(**kw); out = []
    for p, lab, g in CASES:
        spec = RobotSpec(pattern=p); env = make_env("bullet", spec=spec)
        env.unwrapped.sim.close(); env.unwrapped.sim = cls(spec); env.reset()
        out.append(speed(env, g))
    print(f"{label:9s}", " ".join(f"{c[1]}={v:+.4f}" for c, v in zip(CASES, out)), flush=True)
