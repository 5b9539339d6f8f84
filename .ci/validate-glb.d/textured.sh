# The textured reference (vertices split at UV seams, TEXCOORD_0, a material with an embedded
# texture) through the pipeline: a normalized body, a database of three, a synthesized body, a
# batch member and the shape-space export, all textured like the reference; and a textured
# OBJ (vt + .mtl + texture file) converted to GLB (its texture copied beside it).
set -euo pipefail
t="$OUT/textured"
mkdir -p "$t"
"$BIN" normalize --reference "$MH/reference-textured.glb" --out "$t/norm" \
  "$MH/examples-low/body_000.obj" "$MH/examples-low/body_001.obj" "$MH/examples-low/body_002.obj" >/dev/null
cp "$t/norm/body_000.glb" "$OUT/textured-normalized.glb"
"$BIN" analyze --reference "$MH/reference-textured.glb" --out "$t/db.safetensors" "$t/norm/"*.glb >/dev/null
"$BIN" synthesize --db "$t/db.safetensors" "$OUT/textured-synth.glb" >/dev/null
"$BIN" synthesize --db "$t/db.safetensors" --shape-space "$OUT/textured-shape-space.glb" >/dev/null
"$BIN" batch --db "$t/db.safetensors" --out "$t/batch" --count 1 --no-sheet >/dev/null
cp "$t/batch/"*.glb "$OUT/textured-batch.glb"
mkdir -p "$t/obj"
"$BIN" convert "$OUT/textured-synth.glb" "$t/obj/body.obj" >/dev/null
"$BIN" convert "$t/obj/body.obj" "$OUT/textured-from-obj.glb" >/dev/null
cp "$t/obj/"*.png "$OUT/"
