#!/usr/bin/env bash
# BENCHMARKS.md, "## Textured reference": normalize examples-low/body_000..003 with
# reference.glb and with reference-textured.glb, alternating, 3 times each; prints wall
# seconds per run.
set -euo pipefail
BIN=${BIN:-target/release/populace}
MH=${MH:-../shared/data/makehuman}
out=$(mktemp -d)
for i in 1 2 3; do
  for ref in reference reference-textured; do
    s=$(date +%s.%N)
    "$BIN" normalize --reference "$MH/$ref.glb" --out "$out/$ref-$i" "$MH"/examples-low/body_00[0-3].obj >/dev/null
    e=$(date +%s.%N)
    echo "$ref run $i: $(echo "$e - $s" | bc) s"
  done
done
rm -rf "$out"
