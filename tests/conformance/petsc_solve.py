#!/usr/bin/python3
"""Load hodge's L.petsc and M.petsc with petsc4py (MatLoad, distributed over the MPI ranks) and
solve the screened Poisson problem (M + tL) u = M f with KSP CG + a preconditioner.

Run with Debian's python3 under MPI, e.g.
  mpiexec --allow-run-as-root --oversubscribe -x PETSC_DIR -n 2 /usr/bin/python3 petsc_solve.py \
      --dir DIR --t T --rhs f.npy -o u.npy
Rank 0 writes u (the whole vector) to the output .npy.
"""

import argparse
import sys

import numpy as np
import petsc4py

petsc4py.init(sys.argv[:1])
from petsc4py import PETSc  # noqa: E402


def load_mat(path):
    viewer = PETSc.Viewer().createBinary(path, "r")
    A = PETSc.Mat().create(comm=PETSc.COMM_WORLD)
    A.setType(PETSc.Mat.Type.AIJ)
    A.load(viewer)
    viewer.destroy()
    return A


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", required=True)
    ap.add_argument("--t", type=float, required=True)
    ap.add_argument("--rhs", required=True)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    comm = PETSc.COMM_WORLD
    L = load_mat(f"{a.dir}/L.petsc")
    M = load_mat(f"{a.dir}/M.petsc")
    n = L.getSize()[0]
    assert L.getSize() == (n, n) and M.getSize() == (n, n), (L.getSize(), M.getSize())
    assert L.isSymmetric(0.0), "L.petsc is not symmetric"
    # A = M + tL; M's diagonal is inside L's pattern.
    A = L.copy()
    A.scale(a.t)
    A.axpy(1.0, M, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
    f_all = np.load(a.rhs)
    assert f_all.shape == (n,), f_all.shape
    f = A.createVecRight()
    lo, hi = f.getOwnershipRange()
    f.setArray(f_all[lo:hi])
    b = A.createVecLeft()
    M.mult(f, b)
    u = A.createVecRight()
    ksp = PETSc.KSP().create(comm=comm)
    ksp.setOperators(A)
    ksp.setType(PETSc.KSP.Type.CG)
    ksp.getPC().setType(PETSc.PC.Type.GAMG)
    ksp.setNormType(PETSc.KSP.NormType.UNPRECONDITIONED)
    ksp.setTolerances(rtol=1e-12, atol=0.0, max_it=20000)
    ksp.setFromOptions()
    ksp.solve(b, u)
    reason = ksp.getConvergedReason()
    r = b.duplicate()
    A.mult(u, r)
    r.aypx(-1.0, b)
    rel_res = r.norm() / b.norm()
    nnz_l = int(L.getInfo(PETSc.Mat.InfoType.GLOBAL_SUM)["nz_used"])
    scatter, u0 = PETSc.Scatter.toZero(u)
    scatter.scatter(u, u0, False, PETSc.Scatter.Mode.FORWARD)
    if comm.getRank() == 0:
        np.save(a.output, u0.getArray().copy())
        print(f"petsc {'.'.join(map(str, PETSc.Sys.getVersion()))}, {comm.getSize()} ranks, n = {n}, "
              f"nnz(L) = {nnz_l}, CG+GAMG iterations {ksp.getIterationNumber()}, "
              f"reason {reason}, |b - Au|/|b| = {rel_res:.2e}")
    # Destroy every object explicitly, in the same order on every rank: left to Python's
    # garbage collector, petsc4py 3.18's collective cleanup at exit can mismatch across ranks
    # and hang (MPI_ERR_TRUNCATE in PetscGarbageCleanup).
    for obj in (scatter, u0, r, ksp, u, b, f, A, M, L):
        obj.destroy()
    comm.barrier()
    if reason <= 0:
        if comm.getRank() == 0:
            print(f"KSP did not converge (reason {reason})", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
