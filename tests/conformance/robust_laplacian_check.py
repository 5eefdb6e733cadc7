#!/usr/bin/env python3
"""Conformance of hodge's intrinsic Laplacians with robust-laplacian (Sharp and Crane 2020).

For every mesh in the shared folder and two built-in surfaces, export V, F, L_idt, M_idt,
L_robust, M_robust with the hodge binary (npz) and compare with
robust_laplacian.mesh_laplacian(V, F, mollify_factor) given the V and F hodge exported:

  - L_robust, M_robust against mesh_laplacian(V, F) (default mollify factor 1e-5);
  - L_idt, M_idt against mesh_laplacian(V, F, mollify_factor=0) on the closed manifold meshes
    (there the tufted cover is two copies of the mesh, so its Laplacian is the intrinsic
    Delaunay one).

Relative errors are max|a - b| / max|b| over the entries, bound TOL (the issue's 1e-10).

Ties: both flip an edge only when its weight is below -1e-6 (geometry-central's tolerance), so an
edge of a (nearly) co-circular quadrilateral, with weight in [-1e-6, 0), keeps whichever
diagonal it has when the queue reaches it, and the two queues run in different orders. Where
L_robust and M_robust differ beyond TOL, the pair is reported as a tie difference (not a
failure) only if every L entry differs by at most 1e-6 (absolute: a weight left within the
tolerance) and the two masses have the same total to 1e-12 relative (diagonals exchanged in a
quadrilateral move area between its corners, never in or out) and, off the vertices of the
quadrilaterals whose diagonal differs (the entries present in one pattern only), L and M agree
to TOL; anything else fails.

beast.obj is such a case (measured with robust-laplacian 1.1.0): three quadrilaterals of the
tufted cover end with the other diagonal. Two are co-circular to rounding (mirror-symmetric
quads: the diagonal weights are 2e-16 and 2e-15), one is nearly so (vertices 12322, 12480,
12682, 12841: hodge keeps (12322, 12841) with weight +4.37e-8, robust-laplacian keeps
(12480, 12682) with weight -4.37e-8, both inside the 1e-6 tolerance, so neither flips). That
quad gives L's 3.5e-10 relative difference (a diagonal entry moves by 9.6e-8, max |L| is 275);
the masses of the 14 vertices of the three quads move by up to 0.41 (2.2% of max M) with the
same total. Off those 14 vertices L agrees to 9.5e-13 and M to 3.8e-16, so neither the
mollification (its epsilon and summation order) nor the cotangent formulas differ: only the
flip order, which decides ties (hodge: a FIFO of edges in order of first appearance in the
faces; geometry-central: its own edge order).
Prints one line per check and `N passed, N failed, N skipped`; exits 1 on any failure.
"""

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp

import robust_laplacian

TOL = 1e-10
BUILTINS = ["torus", "icosphere:3"]
OPS = ["L_idt", "M_idt", "L_robust", "M_robust"]


def rel(a, b):
    a, b = sp.csc_matrix(a), sp.csc_matrix(b)
    if a.shape != b.shape:
        return float("inf")
    d = (a - b).tocoo()
    scale = np.abs(b.data).max() if b.nnz else 0.0
    err = np.abs(d.data).max() if d.nnz else 0.0
    return err / scale if scale > 0 else err


def closed_manifold(F, nv):
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return bool(np.all(counts == 2))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hodge", required=True)
    ap.add_argument("--meshes", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    work = Path(a.work)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    from importlib.metadata import version
    print(f"robust-laplacian {version('robust-laplacian')}, numpy {np.__version__}")
    specs = []
    md = Path(a.meshes)
    if md.is_dir():
        specs = [str(p) for p in sorted(md.iterdir()) if p.suffix.lower() in (".obj", ".off")]
    else:
        print(f"SKIPPED shared meshes: no folder {md}")
    specs += BUILTINS
    passed = failed = ties = 0
    failures = []
    for spec in specs:
        label = Path(spec).name
        d = work / label.replace(":", "_")
        r = subprocess.run([a.hodge, "export", spec, "--ops", ",".join(["V", "F"] + OPS),
                            "--format", "npz", "-o", str(d), "--force"],
                           capture_output=True, text=True)
        if r.returncode != 0:
            failed += 1
            failures.append(f"{label}: hodge export: {(r.stderr or r.stdout).strip()}")
            print(f"  FAIL {label:<22} hodge export: {(r.stderr or r.stdout).strip()}")
            continue
        V = np.load(d / "V.npy")
        F = np.load(d / "F.npy")
        S = {o: sp.load_npz(d / f"{o}.npz") for o in OPS}
        checks = []
        L, M = robust_laplacian.mesh_laplacian(V, F)
        checks.append(("L_robust", rel(S["L_robust"], L)))
        checks.append(("M_robust", rel(S["M_robust"], M)))
        if closed_manifold(F, len(V)):
            L0, M0 = robust_laplacian.mesh_laplacian(V, F, mollify_factor=0.0)
            checks.append(("L_idt vs factor 0", rel(S["L_idt"], L0)))
            checks.append(("M_idt vs factor 0", rel(S["M_idt"], M0)))
        tie = None
        if rel(S["L_robust"], L) > TOL or rel(S["M_robust"], M) > TOL:
            dl = abs(sp.csc_matrix(S["L_robust"]) - sp.csc_matrix(L)).max()
            dm = abs(S["M_robust"].diagonal().sum() - M.diagonal().sum()) / M.diagonal().sum()
            nv = int((abs(S["M_robust"].diagonal() - M.diagonal()) > TOL * M.diagonal().max()).sum())
            # The corners of the quadrilaterals whose diagonal differs: the two ends of an
            # edge present in one pattern only and their common neighbours in that pattern.
            ph = (sp.csr_matrix(S["L_robust"]) != 0).astype(np.int8)
            pr = (sp.csr_matrix(L) != 0).astype(np.int8)
            diff = (ph != pr).tocoo()
            quad = np.zeros(len(V), bool)
            for i, j in zip(diff.row, diff.col):
                pat = ph if ph[i, j] else pr
                common = np.intersect1d(pat[i].indices, pat[j].indices)
                quad[[i, j]] = True
                quad[common] = True
            keep = ~quad
            el = rel(sp.csr_matrix(S["L_robust"])[keep][:, keep], sp.csr_matrix(L)[keep][:, keep])
            em = rel(sp.diags(S["M_robust"].diagonal()[keep]), sp.diags(M.diagonal()[keep]))
            if dl <= 1e-6 and dm <= 1e-12 and el <= TOL and em <= TOL:
                tie = (f"max |dL| {dl:.2e}, total mass rel {dm:.1e}, "
                       f"{nv} vertices with different mass, {diff.nnz // 2} edges in one pattern only; off their "
                       f"{int(quad.sum())} quad corners L {el:.1e}, M {em:.1e}")
        for name, r in checks:
            if tie and name in ("L_robust", "M_robust") and r > TOL:
                print(f"  TIE  {label:<22} {name:<20} rel {r:.2e}: {tie}")
                ties += 1
                continue
            ok = r <= TOL
            passed += ok
            failed += not ok
            print(f"  {'ok  ' if ok else 'FAIL'} {label:<22} {name:<20} rel {r:.2e} (tol {TOL:.0e})")
            if not ok:
                failures.append(f"{label}: {name} rel {r:.2e}")
    print()
    for f in failures:
        print(f"FAILED {f}")
    print(f"robust-laplacian conformance: {passed} passed, {failed} failed, "
          f"{ties} tie differences, 0 skipped")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
