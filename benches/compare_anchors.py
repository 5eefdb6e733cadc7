#!/usr/bin/env python3
"""Side-by-side ratios: hodge's `anchors` criterion bench against ../shared/anchors/bench_anchors.py.

Both must have run in the same session on the same mesh files (see BENCHMARKS.md for the
commands). Reads ANCHOR_RESULTS/bench_results.json and target/criterion/anchors_<mesh>/<op>/new/
estimates.json, and prints a Markdown table of medians and ratios (hodge / peer; < 1 is faster).
"""
import json, os, sys

# (hodge op id, anchor group, anchor op, anchor lib, what the hodge op includes)
PAIRS = [
    ("load", "load", "read OBJ", "igl.read_triangle_mesh", "read OBJ (parallel parser)"),
    ("load", "load", "read OBJ", "gpytoolbox.read_mesh", "read OBJ"),
    ("load_topology", "load", "read OBJ", "gpytoolbox.read_mesh", "read OBJ + topology"),
    ("load_topology_2t", "load", "read OBJ", "gpytoolbox.read_mesh", "read OBJ + topology, 2 threads"),
    ("cotan_L_from_VF", "laplacian", "cotan L", "igl.cotmatrix", "cotangents + L, no topology"),
    ("cotan_L_topology_given", "laplacian", "cotan L", "igl.cotmatrix", "measures + L on the topology"),
    ("cotan_L_from_VF", "laplacian", "cotan L", "gpytoolbox.cotangent_laplacian", "cotangents + L, no topology"),
    ("mass_barycentric", "mass", "barycentric M", "igl.massmatrix", "areas + barycentric M"),
    ("mass_mixed", "mass", "voronoi M", "igl.massmatrix", "cotangents + mixed M"),
    ("angle_defect", "gauss", "angle defect", "igl.gaussian_curvature", "angles + defects (topology given)"),
    ("meancurv_pipeline", "meancurv", "cotmatrix + voronoi M + M^-1 L V", "igl+scipy",
     "topology + L + mixed M + HN, H, K, k1, k2, normals"),
    ("meancurv_pipeline_2t", "meancurv", "cotmatrix + voronoi M + M^-1 L V", "igl+scipy",
     "the same, 2 threads"),
    ("mcf_symbolic", "mcf", "analyze (symbolic)", "CHOLMOD (amd)", "faer symbolic Cholesky"),
    ("mcf_numeric", "mcf", "numeric factor", "CHOLMOD (amd)", "faer numeric Cholesky"),
    ("mcf_numeric", "mcf", "numeric factor", "CHOLMOD (metis)", "faer numeric Cholesky"),
    ("mcf_solve", "mcf", "solve 3 rhs", "CHOLMOD (amd)", "faer solve, 3 rhs"),
    ("mcf_step", "mcf", "solve (factor+solve)", "scipy spsolve (SuperLU)", "assemble + symbolic + numeric + solve"),
    ("eigs20", "eigs", "20 smallest eigenpairs", "scipy eigsh (ARPACK+SuperLU)", "20 smallest eigenpairs (L, M given)"),
]

# Composite peers: hodge's id against the sum of several peer rows (group, op, lib).
COMPOSITE = [
    ("meancurv_pipeline",
     [("meancurv", "cotmatrix + voronoi M + M^-1 L V", "igl+scipy"),
      ("gauss", "angle defect", "igl.gaussian_curvature")],
     "the curvature job (topology, L, M, HN, H, K, k1, k2, normals, diagnostics)"),
]


def criterion_ms(crit, mesh, id):
    """The median of criterion's `anchors_<mesh>/<id>` run in ms, or None if it did not run."""
    est = os.path.join(crit, f"anchors_{mesh}", id, "new", "estimates.json")
    if not os.path.exists(est):
        return None
    with open(est) as fh:
        return json.load(fh)["median"]["point_estimate"] / 1e6


def main():
    anchor_dir = sys.argv[1] if len(sys.argv) > 1 else "anchor-results"
    crit = sys.argv[2] if len(sys.argv) > 2 else "target/criterion"
    with open(os.path.join(anchor_dir, "bench_results.json")) as fh:
        res = json.load(fh)
    meshes = sorted(res["meshes"], key=lambda m: res["meshes"][m]["info"].get("nF", 0))
    print("| mesh | operation | hodge (ms) | peer | peer (ms) | ratio hodge/peer |")
    print("|---|---|---:|---|---:|---:|")
    for mesh in meshes:
        rows = res["meshes"][mesh]["rows"]
        nf = res["meshes"][mesh]["info"].get("nF")
        for ours, grp, op, lib, what in PAIRS:
            ms = criterion_ms(crit, mesh, ours)
            if ms is None:
                continue
            peer = [r for r in rows if r.get("group") == grp and r.get("lib") == lib
                    and (r.get("op") == op or r.get("op", "").startswith(op)) and "median_ms" in r]
            if not peer:
                continue
            r = peer[0]
            mark = ("*" if r.get("single_run_no_warmup") else "") + \
                   ("!" if (r.get("other_processes_cpu_frac") or 0) >= 0.15 else "")
            print(f"| {mesh} ({nf} F) | {what} | {ms:.1f} | {lib} {op}{mark} | "
                  f"{r['median_ms']:.1f} | {ms / r['median_ms']:.3f} |")
    # hodge's whole curvature job against libigl's whole pipeline as issue 20 defines it
    # (cotmatrix, massmatrix, M^-1 L V and gaussian_curvature): the sum of the peer's rows of
    # the same run, since bench_anchors.py times its angle defect apart from its mean curvature.
    print()
    print("| mesh | hodge | hodge (ms) | peer (sum of its rows) | peer (ms) | peer/hodge |")
    print("|---|---|---:|---|---:|---:|")
    for mesh in meshes:
        rows = res["meshes"][mesh]["rows"]
        nf = res["meshes"][mesh]["info"].get("nF")
        for ours, parts, what in COMPOSITE:
            peer = []
            for grp, op, lib in parts:
                peer += [r["median_ms"] for r in rows if r.get("group") == grp
                         and r.get("lib") == lib and r.get("op") == op and "median_ms" in r][:1]
            if len(peer) != len(parts):
                continue
            for suffix, threads in [("", "1 thread"), ("_2t", "2 threads")]:
                ms = criterion_ms(crit, mesh, ours + suffix)
                if ms is None:
                    continue
                names = " + ".join(f"{lib} {op}" for _, op, lib in parts)
                print(f"| {mesh} ({nf} F) | {what}, {threads} | {ms:.1f} | {names} (1 thread) | "
                      f"{sum(peer):.1f} | {sum(peer) / ms:.2f}× |")
    # hodge against itself: the speed-up from one thread to two.
    print()
    print("| mesh | operation | 1 thread (ms) | 2 threads (ms) | speed-up |")
    print("|---|---|---:|---:|---:|")
    for mesh in meshes:
        nf = res["meshes"][mesh]["info"].get("nF")
        for op in ["load", "load_topology", "cotan_L_topology_given", "meancurv_pipeline"]:
            t = [ms for id in [op, op + "_2t"] if (ms := criterion_ms(crit, mesh, id)) is not None]
            if len(t) == 2:
                print(f"| {mesh} ({nf} F) | {op} | {t[0]:.1f} | {t[1]:.1f} | {t[0] / t[1]:.2f}× |")


if __name__ == "__main__":
    main()
