"""Whether the low chest's given plane could be read off the body's surface.

The low chest contour is five vertices in a shallow V across the front of the chest, so the
plane fitted to them is set by a few millimetres of depth between the middle and the sides.
For each body at rest (truth/NAME.rest-low.obj) this places the five points where the other
23 bodies put theirs (x as a fraction of half the shoulder width, y as a fraction of crotch to
nape), takes the front of the surface there, and fits the plane. It prints per body the
angle (degrees) between that plane and the given one, beside the angle of the mean of the
other 23 bodies' normals, and the largest of each.
Usage: python3 docs/analysis/chest_projection.py   (needs numpy)
"""
import json

import numpy as np

from mh import MH, angle, normal, read_obj

ref = json.loads((MH / "reference-low.landmarks.json").read_text())
landmark = {k: v["vertex"] for k, v in ref["landmarks"].items()}
chest = ref["contours"]["chest"]["vertices"]
bodies = [read_obj(MH / f"truth/body_{i:03d}.rest-low.obj") for i in range(24)]


def frame(v):
    """Crotch height, nape height and half the shoulder width of a body at rest."""
    half_width = abs(v[landmark["l_shoulder"], 0] - v[landmark["r_shoulder"], 0]) / 2
    return v[landmark["crotch"], 1], v[landmark["nape"], 1], half_width


def front(v, tri, x, y):
    """The largest z (the front, +Z) of the surface at (x, y), or NaN off the body."""
    a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    d = (b[:, 1] - c[:, 1]) * (a[:, 0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (a[:, 1] - c[:, 1])
    ok = np.abs(d) > 1e-12
    d = np.where(ok, d, 1.0)
    wa = ((b[:, 1] - c[:, 1]) * (x - c[:, 0]) + (c[:, 0] - b[:, 0]) * (y - c[:, 1])) / d
    wb = ((c[:, 1] - a[:, 1]) * (x - c[:, 0]) + (a[:, 0] - c[:, 0]) * (y - c[:, 1])) / d
    wc = 1.0 - wa - wb
    inside = ok & (wa >= -1e-9) & (wb >= -1e-9) & (wc >= -1e-9)
    z = wa * a[:, 2] + wb * b[:, 2] + wc * c[:, 2]
    return z[inside].max() if inside.any() else np.nan


# Each body's five points in its own frame.
placed = []
for v, _ in bodies:
    y0, y1, half_width = frame(v)
    p = v[chest]
    placed.append(np.c_[p[:, 0] / half_width, (p[:, 1] - y0) / (y1 - y0)])
placed = np.array(placed)
normals = np.array([normal(v[chest]) for v, _ in bodies])
normals *= np.sign(normals[:, 2:3])

print("body  surface  mean of the others   (degrees from the given plane)")
worst_surface = worst_mean = 0.0
for i, (v, tri) in enumerate(bodies):
    y0, y1, half_width = frame(v)
    guess = np.delete(placed, i, 0).mean(0)
    points = np.array([[x * half_width, y0 + f * (y1 - y0), 0.0] for x, f in guess])
    for p in points:
        p[2] = front(v, tri, p[0], p[1])
    given = normals[i]
    surface = angle(normal(points), given)
    mean = angle(np.delete(normals, i, 0).mean(0), given)
    worst_surface, worst_mean = max(worst_surface, surface), max(worst_mean, mean)
    print(f"{i:4d} {surface:8.1f} {mean:8.1f}")
print(f"worst {worst_surface:7.1f} {worst_mean:8.1f}")
