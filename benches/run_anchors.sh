#!/usr/bin/env bash
# Side-by-side comparison with the Python peers, in one run on this machine:
#   1. make spot_s2..s4 (94k, 375k, 1.5M triangles) with ../shared/anchors/make_meshes.py,
#   2. time libigl, gpytoolbox, SciPy and CHOLMOD on them (../shared/anchors/bench_anchors.py),
#   3. time hodge on the same files, single-threaded (`cargo bench --bench anchors`),
#   4. print the ratios (benches/compare_anchors.py).
# Needs the peers' venv: python3 -m venv .venv && .venv/bin/pip install -r ../shared/anchors/requirements.txt
# (and, for CHOLMOD, apt-get install libsuitesparse-dev && .venv/bin/pip install "scikit-sparse<0.5").
set -euo pipefail
cd "$(dirname "$0")/.."
py="${ANCHORS_PYTHON:-.venv/bin/python}"
anchors="../shared/anchors"
meshes="${HODGE_ANCHOR_MESHES:-$PWD/big-meshes}"
results="${ANCHOR_RESULTS:-$PWD/anchor-results}"
levels="${LEVELS:-2 3 4}"
[ -f "$meshes/spot_s4.obj" ] || "$py" "$anchors/make_meshes.py" ../shared/meshes/spot.obj "$meshes" --levels $levels
args=()
for l in $levels; do args+=(--mesh "$meshes/spot_s$l.obj"); done
"$py" "$anchors/bench_anchors.py" "${args[@]}" --results "$results" --reps "${REPS:-3}" \
    --no-superlu-above 400000 --quiet-max-wait "${QUIET_WAIT:-20}"
HODGE_ANCHOR_MESHES="$meshes" cargo bench --bench anchors --bench anchors_solve
python3 benches/compare_anchors.py "$results" target/criterion
