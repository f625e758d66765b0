"""Bullet, one period of a gait after warm-up, every 3rd physics step: dx, z, pitch, normal force
and world-x friction force per module's tips (L+R), box normal."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, json, math, numpy as np
sys.path.insert(0, HERE)
from tracers import bullet_trace
from multiped_lite import RobotSpec
np.set_printoptions(precision=2, suppress=True, linewidth=200)
pat, gait = sys.argv[1], json.loads(sys.argv[2]); ticks = int(sys.argv[3]) if len(sys.argv) > 3 else len(gait)
rec, acts = bullet_trace(RobotSpec(pattern=pat), gait, ticks)
ns = len(rec) // ticks
for t in range(ticks):
    print(f"=== tick {t} action {acts[t].tolist()}  dx tick {1e3*(rec[(t+1)*ns-1]['x'] - (rec[t*ns-1]['x'] if t else rec[0]['x'])):+.2f} mm")
    imp = sum(r['limb_fx'].sum(1) for r in rec[t*ns:(t+1)*ns]) / 240
    print("   friction x impulse per module over the tick (N s):", np.round(imp, 4))
    for k in range(t*ns, (t+1)*ns, 3):
        r = rec[k]; dx = 1e3 * (r['x'] - rec[k-3]['x']) if k >= 3 else 0
        print(f"  {k-t*ns:2d} dx{dx:+.2f} z{r['z']*1e3:5.1f} p{math.degrees(r['pitch']):+5.2f} N{np.round(r['limb_n'].sum(1),1)} Fx{np.round(r['limb_fx'].sum(1),1)} box{np.round(r['box_n'].sum(),1)}")
