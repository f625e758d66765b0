import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, numpy as np, math
sys.path.insert(0, HERE)
from multiped_lite import make_env, RobotSpec
from multiped_lite.policy import TablePolicy
from tracers import bullet_trace
from litetrace import make_recording
np.set_printoptions(precision=4, suppress=True, linewidth=180)

def run_lite(spec, gait, ticks, warmup=12, base=None, **kw):
    from multiped_lite.sim.lite import LiteSimulator
    Rec = make_recording(base or LiteSimulator)
    env = make_env("lite", spec=spec)
    env.unwrapped.sim = Rec(spec, **kw)
    env.reset()
    pi = TablePolicy.from_gait(np.asarray(gait), spec.n_levels)
    obs, _ = env.reset()
    for _ in range(warmup):
        obs, *_ = env.step(pi(obs))
    env.unwrapped.sim.record = rec = []
    acts = []
    for _ in range(ticks):
        a = pi(obs); acts.append(a)
        obs, *_ = env.step(a)
    return rec, np.array(acts)

def main(pattern, gait, ticks=4, warmup=12, base=None, lite_only=False):
    spec = RobotSpec(pattern=pattern)
    n = spec.n_modules
    lrec, acts = run_lite(spec, gait, ticks, warmup, base=base)
    brec, bacts = bullet_trace(spec, gait, ticks, warmup)
    assert (acts == bacts).all()
    ns_l = len(lrec) // ticks; ns_b = len(brec) // ticks
    print("pattern", pattern, "gait", np.asarray(gait).tolist())
    for t in range(ticks):
        print(f"\n=== tick {t} action {acts[t].tolist()}")
        L = lrec[t*ns_l:(t+1)*ns_l]; B = brec[t*ns_b:(t+1)*ns_b]
        xl0 = lrec[t*ns_l-1]["x"] if t else L[0]["x"] - L[0]["dx"]
        xb0 = brec[t*ns_b-1]["x"] if t else None
        print(f" lite dx tick {L[-1]['x']-xl0:+.5f}")
        if xb0 is not None: print(f" bull dx tick {B[-1]['x']-xb0:+.5f}")
        # lite per substep: every 2nd
        print(" lite: j  dx(mm)  loads per module+belly (N) | angles")
        for r in L[::2]:
            print(f"  {r['j']:2d} {r['dx']*1e3:+.3f} {np.round(r['loads'],2)} | {np.round(r['angles'],2)} {'D' if r['drive'] else ''} {r.get('th', 0):+.2f}")
        print(" bullet: step  x(mm)  z(mm) roll(deg) pitch(deg)  tip normal per module (L+R) | box normal")
        for k in range(0, ns_b, 6):
            r = B[k]
            dx = (r['x'] - (B[k-6]['x'] if k >= 6 else (brec[t*ns_b-1]['x'] if t else r['x'])))*1e3
            print(f"  {k:2d} dx{dx:+.3f} z{r['z']*1e3:6.2f} r{math.degrees(r['roll']):+.2f} p{math.degrees(r['pitch']):+.2f} {np.round(r['limb_n'].sum(1),2)} |{np.round(r['box_n'],2)} | {np.round(r['angles'],2)}")

if __name__ == "__main__":
    import json
    pattern = sys.argv[1]; gait = json.loads(sys.argv[2]); ticks = int(sys.argv[3]) if len(sys.argv) > 3 else 4
    base = None
    if len(sys.argv) > 4:
        mod, name = sys.argv[4].split(":"); base = getattr(__import__(mod), name)
    main(pattern, gait, ticks, base=base)
