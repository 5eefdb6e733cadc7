"""Time scipy.sparse.save_npz(compressed=False) on the L and M that benches/export.rs wrote.

Usage: python export_scipy.py DIR RUNS. Prints `scipy_save_npz_s <median seconds>` (and `_min`) for writing
both matrices, and `scipy_save_npz_fsync_s` for the same followed by fsync of each file (hodge's
writers fsync before renaming, so this is the like-for-like number).
"""
import os
import sys
import time

import scipy
import scipy.sparse as sp

d, runs = sys.argv[1], int(sys.argv[2])
mats = {n: sp.load_npz(os.path.join(d, f"{n}.npz")).tocsc() for n in ["L", "M"]}


def once(sync):
    t = time.perf_counter()
    for n, m in mats.items():
        p = os.path.join(d, f"scipy_{n}.npz")
        sp.save_npz(p, m, compressed=False)
        if sync:
            fd = os.open(p, os.O_RDONLY)
            os.fsync(fd)
            os.close(fd)
    return time.perf_counter() - t


for sync, key in [(False, "scipy_save_npz_s"), (True, "scipy_save_npz_fsync_s")]:
    once(sync)  # warm up
    ts = sorted(once(sync) for _ in range(runs))
    print(f"{key} {ts[len(ts) // 2]:.6f}")
    print(f"{key}_min {ts[0]:.6f}")
print(f"scipy {scipy.__version__}, L nnz {mats['L'].nnz}, index dtype {mats['L'].indices.dtype}")
