#!/usr/bin/env bash
# Conformance of hodge's exports with SciPy, libigl and PETSc (not part of `cargo test`).
#
# Installs what it needs: numpy, scipy, libigl and potpourri3d (pinned in requirements.txt) into a venv under
# target/, and Debian's python3-petsc4py (which serves /usr/bin/python3 and brings Open MPI)
# when it is missing. Then runs tests/conformance/conformance.py with the release hodge binary,
# and tests/conformance/robust_laplacian_check.py (robust-laplacian, pinned in requirements.txt).
#
# Environment: HODGE_MESHES (default ../shared/meshes beside the crate), HODGE_BIN (default
# target/release/hodge, built if absent), CONFORMANCE_NO_PETSC=1 to skip the PETSc part.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
here="tests/conformance"
meshes="${HODGE_MESHES:-$root/../shared/meshes}"
hodge="${HODGE_BIN:-$root/target/release/hodge}"

if [[ ! -x "$hodge" ]]; then
    cargo build --release --bin hodge
fi

venv="$root/target/conformance-venv"
py="$venv/bin/python"
if ! "$py" -c 'import numpy, scipy, igl, potpourri3d, robust_laplacian' 2>/dev/null; then
    echo "conformance: installing numpy, scipy, libigl into $venv"
    python3 -m venv "$venv"
    "$py" -m pip install --quiet --disable-pip-version-check -r "$here/requirements.txt"
fi

petsc_args=()
if [[ "${CONFORMANCE_NO_PETSC:-0}" == 1 ]]; then
    petsc_args+=(--no-petsc)
else
    # Debian's petsc4py looks for /usr/lib/petsc (made only by petsc-dev); point it at the
    # installed PETSc instead.
    # (`|| true`: with pipefail, ls finding nothing would otherwise end the script under set -e
    # on a machine without PETSc, before the install below.)
    find_petsc_dir() { { ls -d /usr/lib/petscdir/petsc*/x86_64-linux-gnu-real 2>/dev/null || true; } | sort -V | tail -1; }
    PETSC_DIR="${PETSC_DIR:-$(find_petsc_dir)}"
    if [[ -z "$PETSC_DIR" ]] || ! PETSC_DIR="$PETSC_DIR" /usr/bin/python3 -c 'import petsc4py; petsc4py.init(); from petsc4py import PETSc' 2>/dev/null; then
        echo "conformance: installing python3-petsc4py"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq python3-petsc4py >/dev/null
        PETSC_DIR="$(find_petsc_dir)"
    fi
    export PETSC_DIR
fi

rc=0
# The heat-method geodesic distance against potpourri3d (its own pass/fail count).
"$py" "$here/geodesic.py" --hodge "$hodge" --meshes "$meshes" || rc=$?
"$py" "$here/conformance.py" --hodge "$hodge" --meshes "$meshes" \
    --work "$root/target/conformance" "${petsc_args[@]}" || rc=$?
# The intrinsic Laplacians against robust-laplacian (issue 18; pinned in requirements.txt).
"$py" "$here/robust_laplacian_check.py" --hodge "$hodge" --meshes "$meshes" \
    --work "$root/target/conformance-robust" || rc=$?
exit "$rc"
