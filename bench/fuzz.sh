#!/usr/bin/env bash
# Long fuzz runs of the six targets (BENCHMARKS.md, `## Robustness`): SECS seconds each (600 by
# default), two at a time at nice 19, on the seeds and the bad-input fixtures, with the
# libFuzzer builds `.ci/fuzz-smoke` makes (it builds them first). Corpora grow in
# ${OUT:-/tmp/populace-fuzz}/corpus/TARGET, logs are OUT/TARGET.log; a crash fails the run and
# leaves its input in fuzz/artifacts/TARGET/.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${SECS:-600}
out=${OUT:-/tmp/populace-fuzz}
mkdir -p "$out"
FUZZ_SMOKE_SECONDS=1 bash .ci/fuzz-smoke >/dev/null
host=$(rustc -vV | sed -n 's/^host: //p')
bin="$PWD/fuzz/target/smoke/$host/debug"
bad=tests/fixtures/bad
one() { # TARGET
    local t=$1 corp="$out/corpus/$1"
    mkdir -p "$corp" "fuzz/artifacts/$t"
    cp fuzz/seeds/"$t"/* "$corp"/
    case $t in
        obj) find "$bad" -name '*.obj' -exec cp {} "$corp"/ \; ;;
        glb) find "$bad" -name '*.gl*' -exec cp {} "$corp"/ \; ;;
        sidecar) find "$bad" -name '*.landmarks.json' -exec cp {} "$corp"/ \; ;;
        batch_spec) cp "$bad"/batch/*.json "$corp"/ ;;
    esac
    if nice -n 19 "$bin/$t" "$corp" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
        -max_len=262144 -artifact_prefix="fuzz/artifacts/$t/" >"$out/$t.log" 2>&1; then
        echo "$t: $(grep -E '^Done' "$out/$t.log" | tail -1), $(grep -oE 'cov: [0-9]+' "$out/$t.log" | tail -1)"
    else
        echo "$t FAILED: see $out/$t.log and fuzz/artifacts/$t/"
        return 1
    fi
}
(one obj && one glb && one db) &
a=$!
(one sidecar && one batch_spec && one sandbox) &
b=$!
wait $a && wait $b
