#!/bin/bash
# The normalizer's quality figures of BENCHMARKS.md ("Normalizer"), from examples/fit_diagnostics:
# correspondence and pose series, with the data set's landmarks and with landmarks in the
# reference's convention (each example given the same body's sidecar of the reference's topology).
# usage: bench/normalizer.sh [SHARED_DATA_DIR]   (release build; about 40 minutes on 2 cores)
set -e
D=${1:-../shared/data}; M=$D/makehuman; W=$D/makehuman-wide
cargo build --release --example fit_diagnostics
X=./target/release/examples/fit_diagnostics
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
# Pose series meshes of one topology with the other topology's sidecars (same body, same pose).
mkdir -p "$T/ps-lowlm" "$T/ps-fulllm"
for f in "$M"/pose-series/*.obj; do
  b=$(basename "$f" .obj)
  ln -s "$(realpath "$f")" "$T/ps-lowlm/$b.obj"
  ln -s "$(realpath "$M/pose-series-low/$b.landmarks.json")" "$T/ps-lowlm/$b.landmarks.json"
  ln -s "$(realpath "$M/pose-series-low/$b.obj")" "$T/ps-fulllm/$b.obj"
  ln -s "$(realpath "$M/pose-series/$b.landmarks.json")" "$T/ps-fulllm/$b.landmarks.json"
done
run() { echo "== ${JOINT:+JOINT=$JOINT }${PRIOR_AXIAL:+PRIOR_AXIAL=$PRIOR_AXIAL }${PRIOR_KNEE:+PRIOR_KNEE=$PRIOR_KNEE }${STRETCH_LEGS:+STRETCH_LEGS=$STRETCH_LEGS }${MADE_ONLY:+MADE_ONLY=$MADE_ONLY }${RIGID:+RIGID=$RIGID }${CONVENTION:+CONVENTION=$CONVENTION }$*"; "$X" "$@" | tail -1; }
run correspondence "$M/reference-low.glb" "$M/examples" "$M/examples-low"
run correspondence "$M/reference.glb" "$M/examples-low" "$M/examples"
run correspondence "$M/reference-low.glb" "$M/examples" "$M/examples-low" "$M/examples-low"
run correspondence "$M/reference.glb" "$M/examples-low" "$M/examples" "$M/examples"
run correspondence "$M/reference-low.glb" "$W/examples" "$W/examples-low" "$W/examples-low"
run correspondence "$M/reference.glb" "$W/examples-low" "$W/examples" "$W/examples"
run series "$M/reference-low.glb" "$M/pose-series"
run series "$M/reference.glb" "$M/pose-series-low"
run series "$M/reference-low.glb" "$T/ps-lowlm"
run series "$M/reference.glb" "$T/ps-fulllm"
run series "$M/reference-low.glb" "$M/pose-series-low" oracle
run series "$M/reference.glb" "$M/pose-series" oracle
run rest "$M/reference-low.glb" "$M/examples" "$M/truth" .rest-low
run rest "$M/reference.glb" "$M/examples-low" "$M/truth" .rest
# The wide set's pose series, made by posing its truth bodies with the reference's rig.
run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
run made-series "$M/reference-low.glb" "$W/truth" .rest-low "$W/manifest.json" "$M/reference.glb"
# Where the made series' spread comes from: one kind of joint posed at a time (upper arms, elbows,
# legs, knees, spine), with the mesh fit and with the exact correspondence (oracle); the knees
# aligned rigidly to each body's mean.
for o in 0 1 2,3,7 4 5; do
  export MADE_ONLY=$o
  run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
  run made-series "$M/reference-low.glb" "$W/truth" .rest-low "$W/manifest.json" "$M/reference-low.glb" oracle
done
unset MADE_ONLY
MADE_ONLY=4 RIGID=1 run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
# A perfect vertical anchor (results' centroid heights aligned: what no placement by the feet can
# beat), and the knees held near the landmarks' bend (SolveConfig::prior_knee, off by default).
RIGID=2 run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
export PRIOR_KNEE=30
run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
run made-series "$M/reference-low.glb" "$W/truth" .rest-low "$W/manifest.json" "$M/reference.glb"
run series "$M/reference-low.glb" "$M/pose-series"
run series "$M/reference.glb" "$M/pose-series-low"
run rest "$M/reference-low.glb" "$M/examples" "$M/truth" .rest-low
unset PRIOR_KNEE
# The thighs' and calves' stretch fitted in the refit (SolveConfig::stretch_legs: 1 each bone,
# 2 one a leg), with the full topology's sidecars on the low series, oracle, knees only, anchor.
for sl in 1 2; do
  export STRETCH_LEGS=$sl
  run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
  run made-series "$M/reference-low.glb" "$W/truth" .rest-low "$W/manifest.json" "$M/reference.glb"
  run series "$M/reference-low.glb" "$M/pose-series"
  run series "$M/reference.glb" "$M/pose-series-low"
  run rest "$M/reference-low.glb" "$M/examples" "$M/truth" .rest-low
done
export STRETCH_LEGS=1
run rest "$M/reference.glb" "$M/examples-low" "$M/truth" .rest
run series "$M/reference.glb" "$T/ps-fulllm"
run made-series "$M/reference-low.glb" "$W/truth" .rest-low "$W/manifest.json" "$M/reference-low.glb" oracle
MADE_ONLY=4 run made-series "$M/reference-low.glb" "$W/truth" .rest-low "$W/manifest.json" "$M/reference-low.glb" oracle
MADE_ONLY=4 run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
RIGID=2 run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
# Landmarks of one convention on the made series: REF's (its topology of the same truth body,
# posed alike), or REF's detected afresh on every copy; kept legs and stretched.
for sl in 0 1; do
  export STRETCH_LEGS=$sl
  CONVENTION=.rest-low run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
  CONVENTION=.rest run made-series "$M/reference-low.glb" "$W/truth" .rest-low "$W/manifest.json" "$M/reference.glb"
  CONVENTION=detect run made-series "$M/reference-low.glb" "$W/truth" .rest-low "$W/manifest.json" "$M/reference.glb"
done
unset STRETCH_LEGS
# What each step of the pose refit gives: Powell bone by bone, Gauss-Newton with no prior.
for e in JOINT=0 PRIOR_AXIAL=0; do
  export $e
  run series "$M/reference-low.glb" "$M/pose-series"
  run series "$M/reference.glb" "$M/pose-series-low"
  run rest "$M/reference-low.glb" "$M/examples" "$M/truth" .rest-low
  run made-series "$M/reference.glb" "$W/truth" .rest "$W/manifest.json" "$M/reference-low.glb"
  unset ${e%%=*}
done
SWEEPS=40 run floor "$M/manifest.json" "$M/reference-low.glb" "$M/pose-series-low"
