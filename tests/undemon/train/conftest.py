"""A tiny synthetic KITTI raw dataset shared by the training tests (generated once per session)."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def tiny_kitti_raw(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from undemon.data.synth import generate

    root = tmp_path_factory.mktemp("synth_raw")
    generate(root, layout="raw", sequences=3, frames=6, height=128, width=256, seed=3)
    return root
