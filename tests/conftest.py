"""Shared fixtures: a short `pour run` made once per test session."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


def pour_bin():
    """The `pour` binary: $POUR_BIN, else the release build of this checkout."""
    path = pathlib.Path(os.environ.get("POUR_BIN", ROOT / "target" / "release" / "pour"))
    if not path.is_file():
        pytest.fail(f"{path}: not built; run `cargo build --release -p pour-cli` first")
    return path


@pytest.fixture(scope="session")
def short_run(tmp_path_factory):
    """The cube scene, 0.4 s at 10 fps, every format, no pictures."""
    out = tmp_path_factory.mktemp("run") / "cube"
    subprocess.run(
        [str(pour_bin()), "run", "cube", "--out", str(out), "--duration", "0.4", "--fps", "10",
         "--particles", "800", "--formats", "vtu,ply,obj,bgeo", "--no-render", "--quiet"],
        check=True,
    )
    return out
