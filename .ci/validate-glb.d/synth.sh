# A synthesized rigged body, a batch member and the shape-space export (morph targets), from
# a database made by the demo on the built-in samples.
"$BIN" demo --out "$OUT/demo" --count 2 >/dev/null
cp "$OUT/demo/bodies/body_0000.glb" "$OUT/synth-body.glb"
"$BIN" synthesize --db "$OUT/demo/db.safetensors" --shape-space "$OUT/shape-space.glb" >/dev/null
"$BIN" batch --db "$OUT/demo/db.safetensors" --out "$OUT/batch" --param height=0.3..0.6:0.3 --no-sheet >/dev/null
cp "$OUT/batch/"*.glb "$OUT/"
