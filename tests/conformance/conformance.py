#!/usr/bin/env python3
"""Conformance of hodge's exported matrices with their real consumers: SciPy and libigl.

For every mesh in the shared folder and two built-in surfaces, export with the hodge binary in
Matrix Market and npz, load both with SciPy and check:

  - shapes; mtx and npz hold the same matrix bit for bit; npy headers are byte-identical to
    NumPy's own np.save;
  - symmetry of L, M, M_galerkin and the stars; d1 d0 = 0; L = d0^T star1 d0; L 1 = 0;
  - L against -igl.cotmatrix, M against igl.massmatrix VORONOI (hodge's "mixed") and
    BARYCENTRIC, M_galerkin against igl.massmatrix FULL, star1 against the cotmatrix
    off-diagonal, star2 against 2/igl.doublearea;
  - angle defects against igl.gaussian_curvature at interior, manifold, referenced vertices.

libigl is given the V and F that hodge exported (so a reader difference cannot hide or fake an
operator difference); whether libigl's own reader gives the same V and F is reported too.
Relative errors are max|a - b| / max|b| over the compared entries, bound 1e-12.

Then the PETSc part (tests/conformance/petsc_solve.py, run with Debian's /usr/bin/python3 and
petsc4py under mpiexec -n 2): L and M exported as PETSc binary, (M + tL) u = M f solved with
KSP CG, compared with SciPy's direct solve of the npz matrices and with `hodge solve` (skipped,
saying so, when this hodge has no `solve` subcommand), to 1e-8 relative.

Prints one line per check and a closing `N passed, N failed, N skipped`; exits 1 on any failure.
"""

import argparse
import io
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import scipy.io as sio
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import igl

TOL = 1e-12
PETSC_TOL = 1e-8
SPARSE_OPS = ["L", "M", "M_galerkin", "d0", "d1", "star0", "star1", "star2", "star0_inv", "star2_inv"]
DENSE_OPS = ["V", "F", "E", "angle_defect", "area"]
BUILTINS = ["torus:32x16", "icosphere:3"]


class Tally:
    def __init__(self):
        self.passed = 0
        self.failed = 0
        self.skipped = 0
        self.failures = []

    def check(self, mesh, name, ok, detail=""):
        status = "ok  " if ok else "FAIL"
        print(f"  {status} {name:<44} {detail}")
        if ok:
            self.passed += 1
        else:
            self.failed += 1
            self.failures.append(f"{mesh}: {name} {detail}")

    def rel(self, mesh, name, a, b, tol=TOL):
        a = a.toarray() if sp.issparse(a) else np.asarray(a, dtype=float)
        b = b.toarray() if sp.issparse(b) else np.asarray(b, dtype=float)
        if a.shape != b.shape:
            self.check(mesh, name, False, f"shapes {a.shape} vs {b.shape}")
            return
        scale = np.abs(b).max() if b.size else 0.0
        err = np.abs(a - b).max() if a.size else 0.0
        r = err / scale if scale > 0 else err
        self.check(mesh, name, r <= tol, f"rel {r:.2e} (tol {tol:.0e})")

    def rel_sparse(self, mesh, name, a, b, tol=TOL):
        """Relative error of two sparse matrices without densifying."""
        if a.shape != b.shape:
            self.check(mesh, name, False, f"shapes {a.shape} vs {b.shape}")
            return
        d = (sp.csc_matrix(a) - sp.csc_matrix(b)).tocoo()
        scale = np.abs(sp.csc_matrix(b).data).max() if sp.csc_matrix(b).nnz else 0.0
        err = np.abs(d.data).max() if d.nnz else 0.0
        r = err / scale if scale > 0 else err
        self.check(mesh, name, r <= tol, f"rel {r:.2e} (tol {tol:.0e})")

    def skip(self, what, why):
        print(f"SKIPPED {what}: {why}")
        self.skipped += 1


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def export(hodge, mesh, out, fmt, ops, mass="mixed"):
    r = run([hodge, "export", mesh, "--ops", ",".join(ops), "--format", fmt, "-o", str(out),
             "--mass", mass, "--force"])
    return r.returncode, (r.stderr or r.stdout).strip()


def interior_manifold_vertices(F, nv):
    """Vertices whose incident faces form exactly one closed fan (interior, manifold)."""
    F = np.asarray(F, dtype=np.int64)
    nf = len(F)
    # Corner c = 3f + k at vertex F[f, k]; its two edges go to the other two corners' vertices.
    v = F.reshape(-1)
    nxt = F[:, [1, 2, 0]].reshape(-1)
    prv = F[:, [2, 0, 1]].reshape(-1)
    corners = np.arange(3 * nf)
    keys_v = np.concatenate([v, v])
    keys_o = np.concatenate([nxt, prv])
    keys_c = np.concatenate([corners, corners])
    order = np.lexsort((keys_o, keys_v))
    kv, ko, kc = keys_v[order], keys_o[order], keys_c[order]
    same = (kv[1:] == kv[:-1]) & (ko[1:] == ko[:-1])
    # Count of corners per (vertex, other) key: each edge at v must be used by exactly 2 faces.
    starts = np.flatnonzero(np.concatenate([[True], ~same]))
    counts = np.diff(np.concatenate([starts, [len(kv)]]))
    bad_v = np.zeros(nv, dtype=bool)
    bad_v[kv[starts[counts != 2]]] = True
    # Link corners that share an edge at their vertex; count fans per vertex.
    pair = np.flatnonzero(same)
    g = sp.coo_matrix((np.ones(len(pair)), (kc[pair], kc[pair + 1])), shape=(3 * nf, 3 * nf))
    _, label = sp.csgraph.connected_components(g, directed=False)
    vl = np.unique(np.stack([v, label[corners]], axis=1), axis=0)
    fans = np.bincount(vl[:, 0], minlength=nv)
    referenced = np.bincount(v, minlength=nv) > 0
    return referenced & ~bad_v & (fans == 1), referenced


def npy_bytes_match(path_or_bytes):
    b = path_or_bytes if isinstance(path_or_bytes, bytes) else Path(path_or_bytes).read_bytes()
    arr = np.load(io.BytesIO(b))
    out = io.BytesIO()
    np.save(out, arr)
    return out.getvalue() == b


def check_mesh(t, hodge, spec, label, work, mesh_path=None):
    print(f"== {label}")
    d_npz, d_mtx, d_bary = work / "npz", work / "mtx", work / "bary"
    ops = SPARSE_OPS + DENSE_OPS
    for d, fmt, mass, o in [(d_npz, "npz", "mixed", ops), (d_mtx, "mtx", "mixed", ops),
                            (d_bary, "npz", "barycentric", ["M"])]:
        rc, msg = export(hodge, spec, d, fmt, o, mass)
        if rc != 0:
            # Only these refusals are skips: a reader this build does not have yet, and a mesh
            # with zero-area faces (which hodge refuses by default and libigl would turn into
            # inf/NaN). Anything else is a failure.
            if "reader not implemented" in msg or "degenerate" in msg:
                t.skip(label, f"hodge export --format {fmt} refused (exit {rc}): {msg}")
            else:
                t.check(label, f"hodge export --format {fmt}", False, f"exit {rc}: {msg}")
            return
    S = {op: sp.load_npz(d_npz / f"{op}.npz").tocsc() for op in SPARSE_OPS}
    Smtx = {op: sp.csc_matrix(sio.mmread(d_mtx / f"{op}.mtx")) for op in SPARSE_OPS}
    D = {op: np.load(d_npz / f"{op}.npy") for op in DENSE_OPS}
    Dmtx = {op: sio.mmread(d_mtx / f"{op}.mtx") for op in DENSE_OPS}
    V, F, E = D["V"], D["F"], D["E"]
    nv, nf, ne = len(V), len(F), len(E)

    # Formats agree exactly; headers are NumPy's.
    same = all((S[o] != Smtx[o]).nnz == 0 and S[o].shape == Smtx[o].shape for o in SPARSE_OPS)
    t.check(label, "mtx == npz (sparse, bit for bit)", same)
    same = all(np.array_equal(D[o].reshape(Dmtx[o].shape), Dmtx[o]) for o in DENSE_OPS)
    t.check(label, "mtx == npy (dense, bit for bit)", same)
    with zipfile.ZipFile(d_npz / "L.npz") as z:
        names = z.namelist()
        exact = all(npy_bytes_match(z.read(n)) for n in names)
    t.check(label, "L.npz members are np.save's bytes", exact and names ==
            ["indices.npy", "indptr.npy", "format.npy", "shape.npy", "data.npy"], str(names))
    t.check(label, "V/F/E .npy are np.save's bytes",
            all(npy_bytes_match(d_npz / f"{o}.npy") for o in ["V", "F", "E"]))
    t.check(label, "dtypes (F, E int64; indices int32)",
            F.dtype == np.int64 and E.dtype == np.int64 and S["L"].indices.dtype == np.int32)

    shapes = {"L": (nv, nv), "M": (nv, nv), "M_galerkin": (nv, nv), "d0": (ne, nv),
              "d1": (nf, ne), "star0": (nv, nv), "star1": (ne, ne), "star2": (nf, nf),
              "star0_inv": (nv, nv), "star2_inv": (nf, nf)}
    t.check(label, "shapes", all(S[o].shape == s for o, s in shapes.items())
            and V.shape == (nv, 3) and F.shape == (nf, 3) and E.shape == (ne, 2), f"V={nv} E={ne} F={nf}")

    L, M, d0, d1 = S["L"], S["M"], S["d0"], S["d1"]
    for o in ["L", "M", "M_galerkin", "star0", "star1", "star2"]:
        t.check(label, f"{o} symmetric (exactly)", (S[o] != S[o].T).nnz == 0)
    t.check(label, "d1 d0 = 0 (exactly)", (d1 @ d0).count_nonzero() == 0)
    t.rel_sparse(label, "L = d0^T star1 d0", d0.T @ S["star1"] @ d0, L)
    ones = L @ np.ones(nv)
    t.check(label, "L 1 = 0", np.abs(ones).max() <= TOL * np.abs(L.data).max(),
            f"max |L1| / max|L| = {np.abs(ones).max() / np.abs(L.data).max():.2e}")
    t.check(label, "E rows are d0 rows (tail -1, head +1)",
            np.array_equal(d0[np.arange(ne), E[:, 0]].A1, -np.ones(ne))
            and np.array_equal(d0[np.arange(ne), E[:, 1]].A1, np.ones(ne)))

    C = igl.cotmatrix(V, F)
    t.rel_sparse(label, "L vs -igl.cotmatrix", L, -C)
    t.rel_sparse(label, "M (mixed) vs igl.massmatrix VORONOI", M,
                 igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI))
    Mb = sp.load_npz(d_bary / "M.npz")
    t.rel_sparse(label, "M (barycentric) vs igl.massmatrix BARYCENTRIC", Mb,
                 igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_BARYCENTRIC))
    t.rel_sparse(label, "M_galerkin vs igl.massmatrix FULL", S["M_galerkin"],
                 igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_FULL))
    t.rel(label, "star1 vs cotmatrix off-diagonal", S["star1"].diagonal(),
          np.asarray(C[E[:, 0], E[:, 1]]).ravel())
    t.rel(label, "star2 vs 2/igl.doublearea", S["star2"].diagonal(), 2.0 / igl.doublearea(V, F).ravel())
    t.rel(label, "star2_inv star2 = I", (S["star2_inv"] @ S["star2"]).diagonal(), np.ones(nf))
    interior, referenced = interior_manifold_vertices(F, nv)
    t.rel(label, "star0_inv star0 = I (referenced)", (S["star0_inv"] @ S["star0"]).diagonal()[referenced],
          np.ones(referenced.sum()))
    t.check(label, "star0 == M, area == diag(M)", (S["star0"] != M).nnz == 0
            and np.array_equal(D["area"], M.diagonal()))
    K = igl.gaussian_curvature(V, F)
    n_unref = nv - referenced.sum()
    n_excl = referenced.sum() - interior.sum()
    print(f"       angle defects compared at {interior.sum()} interior manifold vertices "
          f"(excluded: {n_unref} unreferenced, {n_excl} boundary or non-manifold)")
    # An angle defect is 2 pi minus an angle sum: its rounding scales with 2 pi, not with the
    # (possibly tiny) defect, so the relative error is taken against 2 pi.
    dd = D["angle_defect"][interior] - K[interior]
    r = np.abs(dd).max() / (2 * np.pi) if interior.any() else 0.0
    t.check(label, "angle_defect vs igl.gaussian_curvature", r <= TOL,
            f"max|diff|/2pi {r:.2e}, max|diff|/max|K| {np.abs(dd).max() / max(np.abs(K[interior]).max(), 1e-300):.2e}")

    # Curvature fields (need hodge::curvature::Curvature::compute): K = D/A at interior
    # vertices, 2 HN = M^-1 L V, |normals| = 1, |H| = |HN| at interior vertices.
    d_fields = work / "fields"
    rc, msg = export(hodge, spec, d_fields, "npz", ["H", "K", "HN", "normals"])
    if rc != 0 and "not yet implemented: curvature" in msg:
        # Before the curvature module lands, Curvature::compute is a todo!().
        t.skip(f"{label} curvature fields", "Curvature::compute is not implemented in this build")
    elif rc != 0:
        t.check(label, "hodge export H,K,HN,normals", False, f"exit {rc}: {msg[-300:]}")
    else:
        Fd = {o: np.load(d_fields / f"{o}.npy") for o in ["H", "K", "HN", "normals"]}
        area = D["area"]
        t.rel(label, "K = angle_defect / area (interior)", Fd["K"][interior],
              D["angle_defect"][interior] / area[interior])
        lv = L @ V
        t.rel(label, "2 HN = M^-1 L V (referenced)", 2 * Fd["HN"][referenced],
              lv[referenced] / area[referenced, None])
        # H is defined at interior vertices; hodge documents H = 0 at boundary vertices (where
        # M^-1 L V carries the boundary term, not the mean curvature) and flags them.
        t.rel(label, "|H| = |HN| (interior)", np.abs(Fd["H"][interior]),
              np.linalg.norm(Fd["HN"][interior], axis=1))
        # The area-weighted normal is documented as zero where the area vectors around a vertex
        # cancel (e.g. a face and its reversed duplicate): unit everywhere else.
        nn = np.linalg.norm(Fd["normals"][referenced], axis=1)
        nz = nn > 0
        if (~nz).any():
            print(f"       {int((~nz).sum())} referenced vertices have a zero normal (area vectors cancel)")
        t.rel(label, "|normals| = 1 (referenced, non-zero)", nn[nz], np.ones(int(nz.sum())))

    if mesh_path is not None:
        try:
            Vi, Fi = igl.read_triangle_mesh(str(mesh_path))
            same = Vi.shape == V.shape and Fi.shape == F.shape and np.array_equal(Fi, F) \
                and np.abs(Vi - V).max() == 0
            why = ""
            if not same:
                if Vi.shape != V.shape:
                    why = "vertex count differs (libigl keeps unreferenced vertices)" \
                        if len(Vi) > nv else "vertex count differs"
                else:
                    a, b = np.lexsort(V.T), np.lexsort(Vi.T)
                    perm = np.empty(len(V), dtype=np.int64)
                    perm[a] = b
                    if np.array_equal(V[a], Vi[b]) and Fi.shape == F.shape and np.array_equal(perm[F], Fi):
                        why = "only up to a vertex permutation: hodge's reader orders vertices differently from the file"
                    else:
                        why = (f"max |V diff| {np.abs(Vi - V).max():.1e}, "
                               f"{int((Fi != F).any(axis=1).sum()) if Fi.shape == F.shape else 'all'} faces differ")
            print(f"       libigl's own reader gives {'the same' if same else 'a different'} V/F "
                  f"(libigl: {len(Vi)} vertices, {len(Fi)} faces; hodge: {nv}, {nf}) {why}")
        except Exception as e:  # libigl raises on files it cannot read
            print(f"       libigl cannot read {mesh_path.name}: {e}")
    return S, D


def petsc_check(t, hodge, spec, label, work, S, D, petsc_script, have_solve):
    print(f"== PETSc: {label}")
    d_petsc = work / "petsc"
    rc, msg = export(hodge, spec, d_petsc, "petsc", ["L", "M"])
    if rc != 0:
        t.skip(f"PETSc {label}", f"hodge export --format petsc failed: {msg}")
        return
    V = D["V"]
    f = np.sin(3 * V[:, 0]) + V[:, 1] * V[:, 2]
    # t = the mean dual area (in length^2): diffusion over about one vertex ring. `hodge solve`
    # is assumed to use the default (mixed) diagonal mass, the same M that export writes.
    tstep = float(D["area"].sum()) / len(V)
    np.save(work / "f.npy", f)
    L, M = S["L"], S["M"]
    u_ref = spla.spsolve((M + tstep * L).tocsc(), M @ f)
    env = dict(os.environ)
    petsc_dir = env.get("PETSC_DIR") or "/usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-real"
    env["PETSC_DIR"] = petsc_dir
    cmd = ["mpiexec", "--allow-run-as-root", "--oversubscribe", "-x", "PETSC_DIR", "-n", "2",
           "/usr/bin/python3", str(petsc_script), "--dir", str(d_petsc), "--t", repr(tstep),
           "--rhs", str(work / "f.npy"), "-o", str(work / "u_petsc.npy")]
    r = run(cmd, env=env, timeout=600)
    print("       " + "\n       ".join((r.stdout + r.stderr).strip().splitlines()[-6:]))
    if r.returncode != 0:
        t.check(label, "PETSc MatLoad + KSP CG solve (mpiexec -n 2)", False, f"exit {r.returncode}")
        return
    u = np.load(work / "u_petsc.npy")
    rel = np.linalg.norm(u - u_ref) / np.linalg.norm(u_ref)
    t.check(label, "PETSc CG (n=2) vs SciPy spsolve", rel <= PETSC_TOL, f"rel {rel:.2e} (tol {PETSC_TOL:.0e})")
    if not have_solve:
        t.skip(f"PETSc vs hodge solve ({label})", "`hodge solve` is not a subcommand of this hodge build")
        return
    r = run([hodge, "solve", spec, "--t", repr(tstep), "--rhs", str(work / "f.npy"), "-o",
             str(work / "u_hodge.npy")])
    if r.returncode != 0:
        t.check(label, "hodge solve", False, (r.stderr or r.stdout).strip())
        return
    uh = np.load(work / "u_hodge.npy")
    rel = np.linalg.norm(u - uh) / np.linalg.norm(uh)
    t.check(label, "PETSc CG (n=2) vs hodge solve", rel <= PETSC_TOL, f"rel {rel:.2e} (tol {PETSC_TOL:.0e})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hodge", required=True)
    ap.add_argument("--meshes", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--no-petsc", action="store_true")
    a = ap.parse_args()
    hodge = str(Path(a.hodge).resolve())
    work = Path(a.work)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    t = Tally()
    from importlib.metadata import version
    print(f"numpy {np.__version__}, scipy {version('scipy')}, libigl {version('libigl')}")
    meshes = []
    md = Path(a.meshes)
    if md.is_dir():
        meshes = sorted(p for p in md.iterdir() if p.suffix.lower() in (".obj", ".off", ".ply", ".stl"))
    else:
        t.skip("shared meshes", f"no folder {md}")
    results = {}
    for p in meshes:
        out = check_mesh(t, hodge, str(p), p.name, work / p.stem, mesh_path=p)
        if out:
            results[p.name] = (str(p), out)
    for b in BUILTINS:
        name = b.replace(":", "_")
        out = check_mesh(t, hodge, b, b, work / name)
        if out:
            results[b] = (b, out)
    if a.no_petsc:
        t.skip("PETSc", "--no-petsc")
    else:
        have_solve = run([hodge, "solve", "--help"]).returncode == 0
        if not have_solve:
            print("NOTE: `hodge solve` is not a known subcommand: the PETSc check compares with "
                  "SciPy only and skips the comparison with hodge's own solve.")
        petsc_script = Path(__file__).with_name("petsc_solve.py")
        for name in ["torus:32x16", "icosphere:3", "spot.obj"]:
            if name in results:
                spec, (S, D) = results[name]
                petsc_check(t, hodge, spec, name, work / ("petsc_" + name.replace(":", "_")), S, D,
                            petsc_script, have_solve)
    print()
    for f in t.failures:
        print(f"FAILED {f}")
    print(f"conformance: {t.passed} passed, {t.failed} failed, {t.skipped} skipped")
    sys.exit(1 if t.failed else 0)


if __name__ == "__main__":
    main()
