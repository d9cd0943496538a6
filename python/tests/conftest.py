"""Fixtures: one Renderer for the session, the command-line binary the results are compared
with, and the repository's test data. Without an adapter (or without a built `lightwarp`
binary) the tests that need one are skipped by name; under LIGHTWARP_REQUIRE_GPU=1 (CI)
a missing adapter or binary fails instead."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import lightwarp

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
REQUIRED = os.environ.get("LIGHTWARP_REQUIRE_GPU") == "1"


def _missing(why):
    if REQUIRED:
        pytest.fail(f"{why} (LIGHTWARP_REQUIRE_GPU=1)")
    pytest.skip(why)


@pytest.fixture(scope="session")
def renderer():
    try:
        return lightwarp.Renderer()
    except lightwarp.Error as e:
        _missing(f"needs a GPU adapter: {e}")


class Cli:
    """The `lightwarp` binary, run as a user runs it."""

    def __init__(self, path):
        self.path = path

    def run(self, *args, check=True):
        done = subprocess.run([str(self.path), *map(str, args)], capture_output=True, text=True, timeout=300)
        if check and done.returncode != 0:
            raise AssertionError(f"lightwarp {' '.join(map(str, args))}: {done.stderr}")
        return done

    def png(self, tmp_path, *args):
        """Runs a verb into a PNG and returns its pixels as (H, W, 4) uint8."""
        out = tmp_path / f"cli-{len(list(tmp_path.iterdir()))}.png"
        self.run(*args, "-o", out)
        return read_png(out)


def read_png(path):
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


@pytest.fixture(scope="session")
def cli():
    named = os.environ.get("LIGHTWARP_CLI")
    found = [pathlib.Path(named)] if named else [ROOT / "target" / p / "lightwarp" for p in ("release", "debug")]
    for path in found:
        if path.is_file():
            return Cli(path)
    _missing("compares with the command line: no lightwarp binary (cargo build, or set LIGHTWARP_CLI)")


def sphere_normals(size, radius):
    """View-space normals of a sphere of `radius` pixels in a size x size picture (z towards
    the viewer), with a mask of the pixels it covers."""
    c = (np.arange(size) + 0.5 - size / 2) / radius
    x, y = np.meshgrid(c, -c)
    z2 = 1.0 - x * x - y * y
    mask = z2 > 0.0
    n = np.stack([x, y, np.sqrt(np.clip(z2, 0.0, None))], axis=-1)
    n[~mask] = (0.0, 0.0, 1.0)
    return n, mask
