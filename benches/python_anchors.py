#!/usr/bin/env python3
"""Python anchors of issue 14: hodge's Python API against libigl in the same Python process.

From NumPy ``(V, F)`` to a SciPy matrix (or curvature arrays), on spot subdivided to 1.5M
triangles (``spot_s4.obj``, made by ``../shared/anchors/make_meshes.py`` when absent):

  hodge_L        hodge.cotan_laplacian(V, F)                        (csc_array out)
  igl_L          igl.cotmatrix(V, F)
  rust_L         the same job inside Rust (operators::cotan_laplacian, no topology), timed in Rust
                 on the same arrays: hodge_L - rust_L is the hand-over (arrays in, csc_array out)
  hodge_curv     hodge.Mesh(V, F).curvature()                       (arrays out)
  rust_curv      FaceAreas + Topology + Curvature::compute (mixed) inside Rust, as Mesh.curvature()
                 runs it (the anchors bench's `meancurv_pipeline` job)
  pair_L, pair_curv  the Python call and its Rust job alternated in one process (3x the reps):
                 the hand-over's share and the curvature ratio from two medians taken side by side
  igl_curv       igl.cotmatrix + igl.massmatrix(VORONOI) + M^-1 L V + igl.gaussian_curvature

Every measurement runs in a fresh subprocess (``--worker OP``) so that its peak memory is its
own: VmHWM is reset (/proc/self/clear_refs) after loading, the op runs once as warm-up, and the
peak minus the RSS before is reported (tracemalloc would not see Rust's allocations). Times are
the median of ``--reps`` runs after the warm-up. ``--threads 1`` sets RAYON_NUM_THREADS=1 (and
the BLAS/OpenMP thread counts) in the worker's environment; ``default`` leaves rayon alone.

Usage: python benches/python_anchors.py [--mesh spot_s4.obj] [--reps 5] [--json out.json]
Needs numpy, scipy, libigl and the hodge package (pip install ./python).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ONE_THREAD = {
    "RAYON_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "IGL_NUM_THREADS": "1",
}


def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def hwm():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return 0


def reset_hwm():
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def worker(op, mesh, reps):
    import numpy as np

    import hodge

    V, F = hodge.read(mesh)
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    if op.startswith("igl"):
        import igl
        import scipy.sparse as sp
        import scipy.sparse.linalg  # noqa: F401
    if op == "hodge_L":
        def f():
            return hodge.cotan_laplacian(V, F)
    elif op == "igl_L":
        def f():
            return igl.cotmatrix(V, F)
    elif op == "hodge_curv":
        def f():
            return hodge.Mesh(V, F).curvature()
    elif op == "igl_curv":
        def f():
            L = igl.cotmatrix(V, F)
            M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
            HN = -(L @ V) / M.diagonal()[:, None] / 2
            K = igl.gaussian_curvature(V, F)
            return HN, K
    elif op in ("pair_L", "pair_curv"):
        # The Python call and the same job in Rust, alternated in one process: the two medians
        # see the same machine and allocator state, so their ratio is the hand-over's cost.
        job = "laplacian" if op == "pair_L" else "curvature"
        py_call = (lambda: hodge.cotan_laplacian(V, F)) if job == "laplacian" else (
            lambda: hodge.Mesh(V, F).curvature())
        for _ in range(2):  # warm-up
            out = py_call()
            del out
            hodge._hodge._time_rust_job(V, F, job)
        tp, tr = [], []
        for _ in range(reps):
            t0 = time.perf_counter()
            out = py_call()
            tp.append(time.perf_counter() - t0)
            del out
            tr.append(hodge._hodge._time_rust_job(V, F, job))
        return {"op": op, "median_s": statistics.median(tp), "min_s": min(tp),
                "rust_median_s": statistics.median(tr), "rust_min_s": min(tr),
                "peak_bytes": None, "reps": reps}
    elif op in ("rust_L", "rust_curv"):
        job = "laplacian" if op == "rust_L" else "curvature"

        def f():
            return hodge._hodge._time_rust_job(V, F, job)
    else:
        raise SystemExit(f"unknown op {op}")
    before = rss()
    ok = reset_hwm()
    t0 = time.perf_counter()
    out = f()
    warm = time.perf_counter() - t0
    peak = hwm() - before if ok else None
    del out
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        out = f()
        t = time.perf_counter() - t0
        if op.startswith("rust"):
            t = out  # seconds measured inside Rust
        times.append(t)
        del out
    return {"op": op, "median_s": statistics.median(times), "min_s": min(times), "warmup_s": warm,
            "peak_bytes": peak, "reps": reps}


def run(op, mesh, reps, threads):
    env = dict(os.environ)
    if threads == "1":
        env.update(ONE_THREAD)
    else:
        for k in ONE_THREAD:
            env.pop(k, None)
    r = subprocess.run([sys.executable, __file__, "--worker", op, "--mesh", str(mesh), "--reps", str(reps)],
                       capture_output=True, text=True, env=env)
    if r.returncode != 0:
        return {"op": op, "error": r.stderr.strip().splitlines()[-1:]}
    res = json.loads(r.stdout.strip().splitlines()[-1])
    res["threads"] = threads
    return res


def ensure_mesh(path):
    if path.exists():
        return path
    spot = Path(os.environ.get("HODGE_MESHES", ROOT / ".." / "shared" / "meshes")) / "spot.obj"
    make = ROOT / ".." / "shared" / "anchors" / "make_meshes.py"
    print(f"making {path} from {spot} (make_meshes.py --levels 4)", flush=True)
    subprocess.run([sys.executable, str(make), str(spot), str(path.parent), "--levels", "4"], check=True)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mesh", type=Path, default=ROOT / "target" / "anchor-meshes" / "spot_s4.obj")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--worker")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(worker(a.worker, str(a.mesh), a.reps)))
        return
    mesh = ensure_mesh(a.mesh)
    results = []
    for threads in ["1", "default"]:
        for op in ["rust_L", "hodge_L", "igl_L", "rust_curv", "hodge_curv", "igl_curv"]:
            if threads == "default" and op.startswith("igl"):
                continue  # libigl's cotmatrix and friends are single-threaded
            r = run(op, mesh, a.reps, threads)
            results.append(r)
            if "error" in r:
                print(f"{op:11s} threads={threads:7s} ERROR {r['error']}", flush=True)
                continue
            peak = f"{r['peak_bytes'] / 2**20:8.1f} MB" if r["peak_bytes"] is not None else "       ?"
            print(f"{op:11s} threads={threads:7s} median {r['median_s'] * 1e3:9.1f} ms  "
                  f"min {r['min_s'] * 1e3:9.1f} ms  peak {peak}", flush=True)
    by = {(r["op"], r["threads"]): r for r in results if "error" not in r}

    def ratio(a_, b_):
        if a_ in by and b_ in by:
            return by[a_]["median_s"] / by[b_]["median_s"]
        return float("nan")

    for threads in ["1", "default"]:
        for op in ["pair_L", "pair_curv"]:
            r = run(op, mesh, 3 * a.reps, threads)
            results.append(r)
            if "error" in r:
                print(f"{op:11s} threads={threads:7s} ERROR {r['error']}", flush=True)
                continue
            by[(op, threads)] = r
            print(f"{op:11s} threads={threads:7s} Python median {r['median_s'] * 1e3:9.1f} ms, "
                  f"Rust median {r['rust_median_s'] * 1e3:9.1f} ms (alternated)", flush=True)

    def paired(op, t):
        r = by.get((op, t))
        return r["median_s"] / r["rust_median_s"] if r else float("nan")

    print()
    print(f"igl.cotmatrix / hodge.cotan_laplacian, 1 thread:       {ratio(('igl_L', '1'), ('hodge_L', '1')):.2f}x (target >= 2.5)")
    print(f"igl.cotmatrix / hodge.cotan_laplacian, default threads: {ratio(('igl_L', '1'), ('hodge_L', 'default')):.2f}x (target >= 4)")
    for t in ["1", "default"]:
        print(f"hodge.Mesh().curvature() / Rust job, {t} thread(s):    {ratio(('hodge_curv', t), ('rust_curv', t)):.3f} "
              f"(alternated in one process: {paired('pair_curv', t):.3f}; target <= 1.10)")
        print(f"hand-over share of cotan_laplacian, {t} thread(s):     "
              f"{1 - ratio(('rust_L', t), ('hodge_L', t)):.3f} "
              f"(alternated in one process: {1 - 1 / paired('pair_L', t):.3f}; target <= 0.10)")
    print(f"igl curvature pipeline / hodge curvature, 1 thread:    {ratio(('igl_curv', '1'), ('hodge_curv', '1')):.2f}x")
    if ("hodge_L", "1") in by and ("igl_L", "1") in by and by[("igl_L", "1")]["peak_bytes"]:
        print(f"peak memory hodge_L / igl_L (1 thread):                "
              f"{by[('hodge_L', '1')]['peak_bytes'] / by[('igl_L', '1')]['peak_bytes']:.2f} (target <= 1)")
    if a.json:
        a.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
