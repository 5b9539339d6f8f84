"""Reads a populace database with numpy + safetensors only and checks it.

Usage: python db_interop.py DB TRUTH_DIR PCA_JSON

- the header's SHA-256 (over each tensor sorted by name: name bytes, raw bytes; then the
  metadata JSON) matches;
- example j reconstructs as x = mean + components.T @ example_coords[j] to 1e-6 m of the
  truth OBJ it was made from;
- the eigenvalues match numpy's (PCA_JSON) to 1e-6 relative.
"""
import hashlib
import json
import struct
import sys

import numpy as np
from safetensors.numpy import load_file


def obj_vertices(path):
    with open(path) as fh:
        return np.array([[float(t) for t in line.split()[1:4]] for line in fh if line.startswith("v ")])


def main():
    db, truth, pca_json = sys.argv[1:4]
    raw = open(db, "rb").read()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n])
    data = raw[8 + n:]
    meta_json = header["__metadata__"]["populace"]
    meta = json.loads(meta_json)
    assert meta["format"] == "populace-database" and meta["version"] == 1, meta["version"]
    h = hashlib.sha256()
    for name in sorted(k for k in header if k != "__metadata__"):
        a, b = header[name]["data_offsets"]
        h.update(name.encode())
        h.update(data[a:b])
    h.update(meta_json.encode())
    assert h.hexdigest() == header["__metadata__"]["sha256"], "checksum"

    t = load_file(db)
    mean, comps, coords = t["mean"], t["components"], t["example_coords"]
    assert comps.shape == (meta["components"], meta["dimension"]), comps.shape
    names = meta["examples"]
    j = len(names) // 2
    x = mean + comps.T @ coords[j]
    want = obj_vertices(f"{truth}/{names[j]}.obj").ravel()
    err = np.abs(x - want).max()
    assert err < 1e-6, f"{names[j]}: reconstruction off by {err} m"

    ref = json.load(open(pca_json))["eigenvalues_m2"]
    ev = t["eigenvalues"]
    rel = np.abs(ev - np.array(ref[: len(ev)])) / np.array(ref[: len(ev)])
    assert rel.max() < 1e-6, f"eigenvalues off by {rel.max()} relative"
    assert t["skin.joints"].shape == (meta["vertices"], 4)
    print(f"db interop ok: {names[j]} reconstructed to {err:.1e} m from {comps.shape[0]} components; "
          f"{len(ev)} eigenvalues within {rel.max():.1e} of numpy")


if __name__ == "__main__":
    main()
