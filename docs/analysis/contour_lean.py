"""How far the given contour planes of the MakeHuman set can be predicted from body to body.

Each MakeHuman example's contours are the reference's contour vertices on that body, so at
rest (truth/NAME.rest*.obj) a contour's plane leans only with the body's shape. For every
contour this prints, over the 24 bodies, the largest leave-one-out angle (degrees) between a
body's rest plane and the plane predicted from the other 23:
  mean     the mean of the others' normals
  linear   a least-squares line of the normal against the six MakeHuman parameters that
           built the bodies (manifest.json), which the detector never sees
  knn3     the mean of the 3 bodies nearest in those six parameters
Usage: python3 docs/analysis/contour_lean.py [low|full]   (needs numpy)
"""
import json
import sys

import numpy as np

from mh import MH, angle, normal, read_obj

low = (sys.argv[1:] or ["low"])[0] == "low"
ref = json.loads((MH / ("reference-low" if low else "reference")).with_suffix(".landmarks.json").read_text())
bodies = json.loads((MH / "manifest.json").read_text())["bodies"]
keys = ["gender", "age", "muscle", "weight", "height", "proportions"]
M = np.array([[b["macro"][k] for k in keys] for b in bodies])
rest = [read_obj(MH / f"truth/body_{i:03d}.rest{'-low' if low else ''}.obj")[0] for i in range(24)]


print(f"{'contour':12} {'mean':>6} {'linear':>7} {'knn3':>6}   (largest leave-one-out error, degrees)")
for name, c in ref["contours"].items():
    n = np.array([normal(v[c["vertices"]]) for v in rest])
    n *= np.sign(n @ n[0])[:, None]
    worst = {"mean": 0.0, "linear": 0.0, "knn3": 0.0}
    X = np.c_[np.ones(24), M]
    for i in range(24):
        k = [j for j in range(24) if j != i]
        guess = {"mean": n[k].mean(0)}
        coef = np.linalg.lstsq(X[k], n[k], rcond=None)[0]
        guess["linear"] = X[i] @ coef
        d = np.linalg.norm(M[k] - M[i], axis=1)
        guess["knn3"] = n[np.array(k)[np.argsort(d)[:3]]].mean(0)
        for g, v in guess.items():
            worst[g] = max(worst[g], angle(v, n[i]))
    print(f"{name:12} {worst['mean']:6.1f} {worst['linear']:7.1f} {worst['knn3']:6.1f}")
