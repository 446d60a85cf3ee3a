"""Shared helpers of the Python package's tests: where the repository and the `pour`
binary are."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def pour_bin():
    """The `pour` binary: $POUR_BIN, else the release build under $CARGO_TARGET_DIR or
    the checkout's target/."""
    default = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "pour"
    path = pathlib.Path(os.environ.get("POUR_BIN", default))
    if not path.is_file():
        pytest.fail(f"{path}: not built; run `cargo build --release -p pour-cli` first")
    return path


@pytest.fixture(scope="session")
def scenes_dir():
    """The built-in scenes' TOML files."""
    return ROOT / "crates" / "pour-sph" / "scenes"
