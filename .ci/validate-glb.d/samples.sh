# The built-in sample reference, as `populace samples` writes it.
"$BIN" samples --out "$OUT/s" --count 0 >/dev/null && cp "$OUT/s/reference.glb" "$OUT/samples-reference.glb"
