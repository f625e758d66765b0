import sys, math, numpy as np
from multiped_lite import make_env, RobotSpec
from multiped_lite.sim.bullet import BulletSimulator
for pat in sys.argv[1:]:
    spec = RobotSpec(pattern=pat)
    sim = BulletSimulator(spec)
    c = sim._client
    # redo the settle with a trace
    c.resetSimulation(); 
    import multiped_lite.sim.bullet as B
    pb = sim._p
    c.setGravity(0, 0, -9.81)
    c.setPhysicsEngineParameter(fixedTimeStep=1/240, numSolverIterations=50, constraintSolverType=pb.CONSTRAINT_SOLVER_LCP_DANTZIG, globalCFM=B.GLOBAL_CFM, deterministicOverlappingPairs=1)
    plane = c.createCollisionShape(pb.GEOM_PLANE); g = c.createMultiBody(0, plane); c.changeDynamics(g, -1, lateralFriction=1.0)
    sim._robot = sim._build(); sim._targets = sim.level_table[:, 0].copy()
    for m, j in enumerate(sim._joint_ids): c.resetJointState(sim._robot, j, float(sim._targets[m // 2]))
    sim._drive(sim._targets)
    out = []
    for k in range(240):
        c.stepSimulation()
        if k % 12 == 0:
            _, q = c.getBasePositionAndOrientation(sim._robot)
            r, p, y = c.getEulerFromQuaternion(q)
            pose = sim.body_pose()
            out.append(f"{k}:p{math.degrees(p):+.1f}/r{math.degrees(r):+.1f}/z{pose.z*1e3:.0f}")
    print(pat, " ".join(out))
