import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def root():
    return ROOT


@pytest.fixture
def mechlab_bin():
    """The CLI built by `cargo build --release` (or $MECHLAB_BIN)."""
    path = Path(os.environ.get("MECHLAB_BIN", ROOT / "target" / "release" / "mechlab"))
    assert path.is_file(), f"{path}: build the CLI with `cargo build --release` (or set MECHLAB_BIN)"
    return path
