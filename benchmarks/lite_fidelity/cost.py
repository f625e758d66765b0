"""Per-tick cost of lite (default and candidate classes) vs bullet on the oracle gait + walk, 6 modules."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, time, numpy as np
sys.path.insert(0, HERE)
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy, evaluate
from multiped_lite.gaits import play
G = np.array([[1, 2, 0, 2, 2, 0], [2, 0, 0, 0, 0, 2]])
def env_with(cls, spec):
    env = make_env("lite", spec=spec)
    if cls is not None:
        env.unwrapped.sim = cls(spec); env.reset()
    return env
def cost(env, reps=3, fresh=False):
    pi = TablePolicy.from_gait(G, 3)
    best = 1e9
    for _ in range(reps):
        if fresh and hasattr(env.unwrapped.sim, "_plans"): env.unwrapped.sim._plans.clear()
        t = time.perf_counter(); r = evaluate(env, pi); r2 = play(env, "walk", 10)
        best = min(best, (time.perf_counter() - t) / (r.ticks + 12 + r.period * 2 + r2.ticks))
    return best
if __name__ == "__main__":
    which = sys.argv[1:] or ["lite", "bullet"]
    spec = RobotSpec()
    for w in which:
        if w == "bullet":
            print("bullet ms/tick", round(1e3 * cost(make_env("bullet"), reps=1), 3))
        elif w == "lite":
            print("lite ms/tick", round(1e3 * cost(env_with(None, spec)), 3))
        else:
            mod, name = w.split(":")
            cls = getattr(__import__(mod), name)
            print(w, "ms/tick", round(1e3 * cost(env_with(cls, spec)), 3))
