"""What the analysis scripts share: where the MakeHuman set is, an OBJ reader, plane normals."""
from pathlib import Path

import numpy as np

MH = Path(__file__).resolve().parents[2] / "../shared/data/makehuman"


def read_obj(path):
    """The vertices (n x 3) and the faces fanned into triangles (m x 3, 0-based) of an OBJ."""
    vertices, triangles = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                vertices.append([float(t) for t in line.split()[1:4]])
            elif line.startswith("f "):
                face = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
                triangles += [[face[0], face[k], face[k + 1]] for k in range(1, len(face) - 1)]
    return np.array(vertices), np.array(triangles, dtype=int)


def normal(p):
    """The unit normal of the least-squares plane through the points `p` (sign arbitrary)."""
    return np.linalg.svd(p - p.mean(0))[2][2]


def angle(a, b):
    """The angle in degrees between two plane normals, whatever their signs."""
    return np.degrees(np.arccos(min(1.0, abs(a @ b) / np.linalg.norm(a) / np.linalg.norm(b))))
