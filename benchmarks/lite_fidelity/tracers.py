"""Instrumented runs of the two models: per physics step / sub-step records.

bullet_trace(spec, gait, ticks): per physics step (240 Hz) body pose (x,z,roll,pitch,yaw),
limb angles, normal force per limb tip (left+right summed per module) and per box,
and per-limb contact point velocity (slip) in world x.
lite_trace(spec, gait, ticks, sim_cls): per sub-step loads per support point, body x.
"""
import math
import numpy as np
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy


def _policy(gait, k):
    return TablePolicy.from_gait(np.asarray(gait), k)


def bullet_trace(spec, gait, ticks, warmup=12):
    env = make_env("bullet", spec=spec)
    sim = env.unwrapped.sim
    c, p = sim._client, sim._p
    n = spec.n_modules
    rec = []
    robot = sim._robot
    joint_ids = sim._joint_ids
    link_to_mod = {}
    for m, j in enumerate(joint_ids):
        link_to_mod[j] = ("limb", m // 2, m % 2)
    box_links = [-1] + [j for j in range(c.getNumJoints(robot)) if j not in joint_ids]
    for bi, j in enumerate(box_links):
        link_to_mod[j] = ("box", bi, 0)
    orig_step = sim.step
    recording = [False]

    def step(levels):
        levels = np.asarray(levels, dtype=int)
        sim._targets = sim.level_table[np.arange(n), levels]
        sim._drive(sim._targets)
        for _ in range(sim._substeps):
            c.stepSimulation()
            if not recording[0]:
                continue
            pose = sim.body_pose()
            _, q = c.getBasePositionAndOrientation(robot)
            roll, pitch, yaw = c.getEulerFromQuaternion(q)
            limb_n = np.zeros((n, 2))
            box_n = np.zeros(n)
            limb_fric = np.zeros((n, 2))  # world-x friction force on limb tips
            cpx = np.full((n, 2), np.nan)
            for cp in c.getContactPoints(bodyA=robot):
                link = cp[3]
                kind, i, side = link_to_mod[link]
                fn = cp[9]
                # lateral friction 1 and 2 with directions
                f1, d1, f2, d2 = cp[10], cp[11], cp[12], cp[13]
                fx = f1 * d1[0] + f2 * d2[0]
                if kind == "limb":
                    limb_n[i, side] += fn
                    limb_fric[i, side] += fx
                    cpx[i, side] = cp[5][0]
                else:
                    box_n[i] += fn
            # link velocities of tips: use contact-point world positions difference later
            ls = c.getLinkStates(robot, joint_ids, computeLinkVelocity=1)
            vel = np.array([s[6] for s in ls])  # world linear vel of link frame (hip)
            rec.append(dict(x=pose.x, y=pose.y, z=pose.z, roll=roll, pitch=pitch, yaw=yaw,
                            angles=sim.limb_angles(), limb_n=limb_n, box_n=box_n,
                            limb_fx=limb_fric, cpx=cpx))
    sim.step = step
    pi = _policy(gait, spec.n_levels)
    obs, _ = env.reset()
    for _ in range(warmup):
        obs, *_ = env.step(pi(obs))
    recording[0] = True
    acts = []
    for _ in range(ticks):
        a = pi(obs)
        acts.append(a)
        obs, *_ = env.step(a)
    env.close()
    return rec, np.array(acts)


def lite_trace(spec, gait, ticks, warmup=12, sim_cls=None, **kw):
    from multiped_lite.sim import lite as L
    env = make_env("lite", spec=spec)
    if sim_cls is not None:
        env.unwrapped.sim = sim_cls(spec, **kw)
        env.unwrapped.reset()
    sim = env.unwrapped.sim
    rec = []
    recording = [False]
    orig_plan = sim._plan

    def plan(err0, targets):
        pl = orig_plan(err0, targets)
        # recompute per-substep loads for the record
        ns = sim.substeps
        sign = np.sign(err0)[None, :]
        ref = targets[None, :] - sign * L.servo_error(err0[None, :], sim._nref[:, None], sim._max_step)
        pl._ref = ref
        return pl
    sim._plans.clear()
    sim._plan = plan
    orig_step = sim.step

    def step(levels):
        if recording[0]:
            sim._plans.clear()
        orig_step(levels)
        if recording[0]:
            pose = sim.body_pose()
            rec.append(dict(x=pose.x, z=pose.z, loads=sim.loads().copy(), angles=sim.limb_angles(),
                            pitch=-math.atan(sim._g1)))
    sim.step = step
    pi = _policy(gait, spec.n_levels)
    obs, _ = env.reset()
    for _ in range(warmup):
        obs, *_ = env.step(pi(obs))
    recording[0] = True
    for _ in range(ticks):
        obs, *_ = env.step(pi(obs))
    env.close()
    return rec
