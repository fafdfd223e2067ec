"""Shared fixtures: the repository, the shared assets beside it, the CLI."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: ../shared/assets beside the repository (CI clones the repo next to `shared`).
ASSETS = Path(os.environ.get("MUSLIN_ASSETS", ROOT.parent / "shared" / "assets"))
GCD = ASSETS / "patterns" / "garmentcodedata"
#: A 10 000-face body: the batch tests stay cheap with it.
BODY_10K = ASSETS / "bodies" / "makehuman_female_young_body_10k.obj"
MEAN_ALL = ASSETS / "bodies" / "mean_all.obj"


def asset(relative: str) -> Path:
    path = ASSETS / relative
    assert path.exists(), f"shared asset missing: {path} (set MUSLIN_ASSETS)"
    return path


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `muslin` binary of this checkout (built if missing)."""
    exe = ROOT / "target" / "release" / "muslin"
    if not exe.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "muslin-cli"], cwd=ROOT, check=True
        )
    return exe


@pytest.fixture(scope="session")
def gcd_samples() -> list[Path]:
    """The first 10 GarmentCodeData samples (sorted)."""
    samples = sorted(GCD.glob("*/*_specification.json"))[:10]
    assert len(samples) == 10, f"expected 10 samples in {GCD}"
    return samples
