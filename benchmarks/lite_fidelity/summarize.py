"""Metrics of every lite variant's JSON (lite_*.json) against bullet_ref.json."""
import os
HERE = os.path.dirname(os.path.abspath(__file__))
import json, glob, numpy as np
from scipy.stats import spearmanr
ref = json.load(open(HERE + "/bullet_ref.json"))["ref"]
names = list(ref)
groups = {"all": names, "17x2": [k for k in names if "/" in k and k.split("/")[0] in ("SLSLSL", "SLSLSLSL")],
          "random20": [k for k in names if k.startswith("random")], "small(1-3 mod)": [k for k in names if k.split("/")[0] in ("L", "LS", "SL", "SLS", "LSL")]}
def sg(v, still): return 0 if abs(v) < still else int(np.sign(v))
for f in sorted(glob.glob("/tmp/diag15/lite_*.json")):
    lite = json.load(open(f)); print("==", f.rsplit("/", 1)[1][5:-5])
    for g, ks in groups.items():
        a = [lite[k] for k in ks]; b = [ref[k] for k in ks]
        rho = spearmanr(a, b).statistic
        bad = [k for k in ks if sg(lite[k], 0.005) != sg(ref[k], 0.005)]
        fast = [k for k in ks if ref[k] >= 0.3 * 0.1151]
        rel = [abs(lite[k] / ref[k] - 1) for k in fast]
        print(f"   {g:15s} n={len(ks):2d} Spearman {rho:.3f}  sign disagreements(|v|>=0.005 BL/s) {len(bad):2d}  "
              f"fast(>=0.3*oracle3D) within 20%: {sum(r <= .2 for r in rel)}/{len(rel)}  median |rel| {np.median(rel) if rel else 0:.0%}  {bad[:5]}")
