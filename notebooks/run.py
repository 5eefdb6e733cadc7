#!/usr/bin/env python3
"""Execute hodge's notebooks top to bottom and check that their committed outputs are current.

    python notebooks/run.py            # execute into a temporary copy, compare with the committed
    python notebooks/run.py --write    # execute and save the outputs in place (what is committed)
    python notebooks/run.py 03-steiner # only the notebooks whose names contain an argument

Every notebook ends with a cell tagged ``key-numbers`` that prints one JSON object: the numbers
the notebook asserts. Without --write the fresh numbers are compared with the committed ones:
strings, booleans and integers exactly, floats to a relative tolerance of 1e-6 (absolute 1e-9
for numbers at rounding level, such as a residual of 1e-15). Images are not compared byte for
byte. Any error in any cell, a missing key-numbers cell or a mismatch exits with status 1.

The kernel is the Python running this script (ipykernel's "python3"), with MPLBACKEND=Agg and
HODGE_MESHES defaulting to ../shared/meshes beside the repository.
"""

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
CELL_TIMEOUT = 600  # seconds per cell
REL_TOL, ABS_TOL = 1e-6, 1e-9


def key_numbers(nb, name):
    """The JSON object printed by the cell tagged key-numbers (None if it has no output)."""
    cells = [c for c in nb.cells if "key-numbers" in c.get("metadata", {}).get("tags", [])]
    if len(cells) != 1:
        raise SystemExit(f"{name}: expected one cell tagged key-numbers, found {len(cells)}")
    text = "".join(o.get("text", "") for o in cells[0].get("outputs", []) if o.get("output_type") == "stream")
    if not text.strip():
        return None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise SystemExit(f"{name}: the key-numbers cell did not print one JSON object ({e})")


def differences(old, new, path=""):
    """Where two key-number trees differ beyond the tolerances (a list of lines)."""
    if isinstance(old, dict) and isinstance(new, dict):
        out = [f"{path}/{k}: only in the committed outputs" for k in old.keys() - new.keys()]
        out += [f"{path}/{k}: only in the fresh outputs" for k in new.keys() - old.keys()]
        for k in sorted(old.keys() & new.keys()):
            out += differences(old[k], new[k], f"{path}/{k}")
        return out
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            return [f"{path}: length {len(old)} committed, {len(new)} fresh"]
        return [d for i, (a, b) in enumerate(zip(old, new)) for d in differences(a, b, f"{path}[{i}]")]
    if isinstance(old, float) or isinstance(new, float):
        if isinstance(old, (int, float)) and isinstance(new, (int, float)) and not isinstance(old, bool):
            if math.isclose(old, new, rel_tol=REL_TOL, abs_tol=ABS_TOL):
                return []
        return [f"{path}: committed {old!r}, fresh {new!r}"]
    return [] if old == new else [f"{path}: committed {old!r}, fresh {new!r}"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help="save the executed notebooks in place")
    ap.add_argument("only", nargs="*", help="run only notebooks whose file names contain one of these")
    a = ap.parse_args()
    os.environ["MPLBACKEND"] = "Agg"
    os.environ.setdefault("HODGE_MESHES", str((REPO / ".." / "shared" / "meshes").resolve()))
    paths = sorted(HERE.glob("[0-9][0-9]-*.ipynb"))
    if a.only:
        paths = [p for p in paths if any(s in p.name for s in a.only)]
    if not paths:
        raise SystemExit("no notebooks found")
    failed, total = [], time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hodge-notebooks-") as tmp:
        for path in paths:
            nb = nbformat.read(path, as_version=4)
            committed = key_numbers(nb, path.name)
            t0 = time.perf_counter()
            client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                                    resources={"metadata": {"path": str(HERE)}})
            try:
                client.execute()
            except Exception as e:  # CellExecutionError and timeouts: report and go on
                print(f"FAIL {path.name}: {str(e).strip().splitlines()[-1] if str(e).strip() else e!r}")
                print(str(e)[-3000:])
                failed.append(path.name)
                continue
            secs = time.perf_counter() - t0
            fresh = key_numbers(nb, path.name)
            if fresh is None:
                print(f"FAIL {path.name}: the key-numbers cell printed nothing")
                failed.append(path.name)
                continue
            if a.write:
                nbformat.write(nb, path)
                print(f"ok   {path.name} written ({secs:.1f} s): {json.dumps(fresh)}")
                continue
            nbformat.write(nb, Path(tmp) / path.name)
            diff = ["no committed outputs (run with --write)"] if committed is None else differences(committed, fresh)
            if diff:
                print(f"FAIL {path.name} ({secs:.1f} s): the committed outputs are not those of the current code")
                for d in diff:
                    print(f"     {d}")
                failed.append(path.name)
            else:
                print(f"ok   {path.name} ({secs:.1f} s): {len(json.dumps(fresh))} bytes of key numbers agree")
    print(f"{len(paths) - len(failed)} of {len(paths)} notebooks passed in {time.perf_counter() - total:.1f} s")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
