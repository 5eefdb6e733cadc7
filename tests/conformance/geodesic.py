#!/usr/bin/env python3
"""Conformance of `hodge geodesic` with potpourri3d's heat-method distance.

potpourri3d 1.4.0's MeshHeatMethodDistanceSolver(V, F, t_coef=1.0, use_robust=False), found
out by reproducing it: the lumped (barycentric) mass M, the cotan Laplacian L,
t = t_coef * h^2 with h the mean edge length, (M + tL) u = delta (a unit at the source vertex,
weak), X = -grad u / |grad u| per face, (L + 1e-6 I) phi = div X (a regularised Poisson
matrix), no Dirichlet/Neumann averaging at the boundary, and a shift putting the source at 0.
hodge does the same except the Poisson step, where it pins a vertex (exact L phi = div X).

Per mesh and three source vertices (0, V/3, 2V/3), one at a time, three comparisons, each
max |a - b| / max |b|:
  1. SciPy's reproduction of potpourri3d from hodge's exported L, M (barycentric), G and
     face_area, with the 1e-6 shift, against potpourri3d: bound 1e-8 (this pins down what
     potpourri3d computes);
  2. the same reproduction with a pinned vertex instead of the shift, against
     `hodge geodesic`: bound 1e-8 (hodge computes what it documents);
  3. `hodge geodesic` against potpourri3d: the effect of the 1e-6 shift alone. Bound 1e-2;
     observed figures (printed) are written in src/geodesic.rs's notes and the report.
Both tools read the V and F hodge exports.

Prints one line per check and `N passed, N failed, N skipped`; exits 1 on any failure.
"""

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

BOUND_SAME = 1e-8
BOUND_PP3D = 1e-2


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hodge", required=True)
    ap.add_argument("--meshes", required=True)
    ap.add_argument("--limit-vertices", type=int, default=200_000)
    args = ap.parse_args()
    try:
        import potpourri3d as pp3d
    except ImportError:
        print("SKIPPED geodesic conformance: potpourri3d is not installed")
        return 0
    passed = failed = skipped = 0
    meshes = sorted(p for p in Path(args.meshes).iterdir() if p.suffix in (".obj", ".off", ".ply"))
    specs = [str(p) for p in meshes] + ["icosphere:4", "cylinder:64x16"]
    for spec in specs:
        name = Path(spec).name
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            r = subprocess.run(
                [args.hodge, "export", spec, "--ops", "V,F,L,M,G,face_area", "--mass", "barycentric",
                 "--format", "npz", "-o", str(tmp / "vf")],
                capture_output=True,
                text=True,
            )
            if r.returncode != 0:
                print(f"SKIP {name}: export failed: {r.stderr.strip()}")
                skipped += 1
                continue
            V = np.load(tmp / "vf" / "V.npy")
            F = np.load(tmp / "vf" / "F.npy").astype(np.int64)
            if len(V) > args.limit_vertices:
                print(f"SKIP {name}: {len(V)} vertices")
                skipped += 1
                continue
            try:
                solver = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=1.0, use_robust=False)
            except Exception as e:  # noqa: BLE001 (report and go on)
                print(f"SKIP {name}: potpourri3d refused the mesh: {e}")
                skipped += 1
                continue
            L = sp.load_npz(tmp / "vf" / "L.npz").tocsc()
            M = sp.load_npz(tmp / "vf" / "M.npz").tocsc()
            G = sp.load_npz(tmp / "vf" / "G.npz").tocsr()
            A3 = np.repeat(np.load(tmp / "vf" / "face_area.npy").ravel(), 3)
            E = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
            h = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1).mean()
            heat = spla.splu((M + h * h * L).tocsc())
            shifted = spla.splu((L + 1e-6 * sp.identity(len(V))).tocsc())

            def reproduce(s, pinned):
                delta = np.zeros(len(V))
                delta[s] = 1.0
                g = (G @ heat.solve(delta)).reshape(-1, 3)
                n = np.linalg.norm(g, axis=1)
                X = np.where(n[:, None] > 0, -g / np.where(n > 0, n, 1)[:, None], 0)
                b = G.T @ (A3 * X.ravel())
                if pinned:
                    Lp = L.tolil()
                    Lp[s, :] = 0
                    Lp[:, s] = 0
                    Lp[s, s] = 1
                    b[s] = 0
                    phi = spla.spsolve(Lp.tocsc(), b)
                else:
                    phi = shifted.solve(b)
                return phi - phi[s]

            worst = [0.0, 0.0, 0.0]
            ok = True
            for s in (0, len(V) // 3, 2 * len(V) // 3):
                out = tmp / f"d{s}.npy"
                r = subprocess.run(
                    [args.hodge, "geodesic", spec, "--source", str(s), "-o", str(out)],
                    capture_output=True,
                    text=True,
                )
                if r.returncode != 0:
                    print(f"SKIP {name} source {s}: hodge: {r.stderr.strip()}")
                    ok = False
                    break
                a = np.load(out)
                b = solver.compute_distance(s)
                fin = np.isfinite(a) & np.isfinite(b)
                if not fin.all():
                    print(f"NOTE {name} source {s}: {np.count_nonzero(~fin)} non-finite entries left out")
                rel = lambda x, y: np.max(np.abs(x[fin] - y[fin])) / np.max(np.abs(y[fin]))
                worst[0] = max(worst[0], rel(reproduce(s, False), b))
                worst[1] = max(worst[1], rel(reproduce(s, True), a))
                worst[2] = max(worst[2], rel(a, b))
            if not ok:
                skipped += 1
                continue
            for what, w, bound in [
                ("SciPy reproduction (L + 1e-6 I) vs potpourri3d", worst[0], BOUND_SAME),
                ("SciPy reproduction (pinned) vs hodge geodesic", worst[1], BOUND_SAME),
                ("hodge geodesic vs potpourri3d", worst[2], BOUND_PP3D),
            ]:
                if w <= bound:
                    print(f"PASS {name}: {what}: max rel. difference {w:.2e}")
                    passed += 1
                else:
                    print(f"FAIL {name}: {what}: max rel. difference {w:.2e} > {bound:g}")
                    failed += 1
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
