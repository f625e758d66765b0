"""Do the 3D motors saturate (3 N m) during the oracle gait's impacts? Applied torque and lag of
each module's left limb vs the lite servo profile (kinematic, unlimited torque)."""
import sys, json, numpy as np
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy
from multiped_lite.sim.lite import servo_error
np.set_printoptions(precision=2, suppress=True, linewidth=200)
pat, gait = sys.argv[1], np.array(json.loads(sys.argv[2]))
spec = RobotSpec(pattern=pat); env = make_env("bullet", spec=spec); sim = env.unwrapped.sim; c = sim._client
pi = TablePolicy.from_gait(gait, 3); obs, _ = env.reset()
for _ in range(12): obs, *_ = env.step(pi(obs))
n = spec.n_modules
for t in range(len(gait)):
    a = pi(obs); tg = sim.level_table[np.arange(n), a]
    start = sim.limb_angles(); sim._targets = tg; sim._drive(tg)
    print(f"tick {t} action {a.tolist()}   (|torque| N m per module, left limb; lag = measured - ideal servo, rad)")
    for k in range(60):
        c.stepSimulation()
        if k % 3 == 2 and k < 30:
            st = c.getJointStates(sim._robot, sim._joint_ids[0::2])
            tq = np.array([s[3] for s in st]); ang = np.array([s[0] for s in st])
            ideal = tg - np.sign(tg - start) * servo_error(tg - start, k + 1, spec.motor_speed_rad_s / 240)
            print(f"  step {k+1:2d} torque {np.abs(tq)}  lag {ang - ideal}")
    u = env.unwrapped; u._levels = u._measure_levels(); u._prev_level, u._level = u._level, int(u._levels[0]); obs = u._obs()
