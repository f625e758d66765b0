"""Sensitivity of the prototypes to contact stiffness / damping / inner steps."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import sys, json, numpy as np
sys.path.insert(0, HERE)
import pitchlite as P
from quick import CASES, speed, lite_env
import coupledlite, sliplite
ref = json.load(open(HERE + "/quick_bullet.json"))
print("case order:", [c[1] for c in CASES]); print("bullet      ", " ".join(f"{ref[c[1]]:+.4f}" for c in CASES))
SETTINGS = [(0.001, 1.0, 3), (0.003, 1.0, 3), (0.0003, 1.0, 3), (0.001, 0.3, 3), (0.001, 3.0, 3), (0.001, 1.0, 6), (0.001, 1.0, 1), (0.003, 1.0, 1)]
for clsname in sys.argv[1:]:
    cls = {"CoupledLite": coupledlite.CoupledLite, "SlipLite": sliplite.SlipLite}.get(clsname) or getattr(P, clsname)
    for delta, zeta, inner in (SETTINGS):
        P.CONTACT_DELTA, P.ZETA, P.INNER = delta, zeta, inner
        v = [speed(lite_env(cls, p), g) for p, lab, g in CASES]
        print(f"{clsname[:6]} d={delta} z={zeta} in={inner}:", " ".join(f"{x:+.4f}" for x in v))
