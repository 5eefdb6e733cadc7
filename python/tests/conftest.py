import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
MESHES = pathlib.Path(os.environ.get("HODGE_MESHES", ROOT / ".." / "shared" / "meshes"))
HODGE_BIN = pathlib.Path(os.environ.get("HODGE_BIN", ROOT / "target" / "release" / "hodge"))


def shared_mesh(name: str) -> pathlib.Path:
    """The path of a shared mesh, or skip the test saying why."""
    p = MESHES / name
    if not p.exists():
        pytest.skip(f"SKIPPED: shared mesh {p} absent (set HODGE_MESHES)")
    return p


def hodge_cli(*args: str) -> subprocess.CompletedProcess:
    """Run the release `hodge` binary, or skip when it has not been built."""
    if not HODGE_BIN.exists():
        pytest.skip(f"SKIPPED: no CLI at {HODGE_BIN} (cargo build --release --bin hodge, or set HODGE_BIN)")
    r = subprocess.run([str(HODGE_BIN), *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r
