"""Shared fixtures: the repository, the shipped scenarios and the dtfel binary
(the CLI the package must agree with)."""

import os
import pathlib
import shutil
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
ALL_SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))


def _general(path):
    """A `discrete` or `continuous` plant (docs/plants.md), or a normal-form
    plant with channels (`order` a list, docs/scenario-format.md)."""
    import re

    text = path.read_text()
    return (
        re.search(r'^kind\s*=\s*"(discrete|continuous)"', text, re.M) is not None
        or re.search(r"^order\s*=\s*\[", text, re.M) is not None
    )


# Every shipped scenario is simulated by the package (the parity test); the
# one-channel normal-form ones are also swept and studied there, the others in
# test_channels.py.
SCENARIOS = [p for p in ALL_SCENARIOS if not _general(p)]
GENERAL_SCENARIOS = [p for p in ALL_SCENARIOS if _general(p)]


def _binary():
    env = os.environ.get("DTFEL_BIN")
    if env:
        return pathlib.Path(env)
    for p in (REPO / "target" / "release" / "dtfel", shutil.which("dtfel")):
        if p and pathlib.Path(p).is_file():
            return pathlib.Path(p)
    return None


@pytest.fixture(scope="session")
def cli():
    """Runs the dtfel binary: ``cli(*args, cwd=...)`` -> CompletedProcess."""
    b = _binary()
    if b is None:
        pytest.fail("the dtfel binary is needed (set DTFEL_BIN or cargo build --release)")

    def run(*args, cwd=None, check=True):
        r = subprocess.run([str(b), *map(str, args)], cwd=cwd, capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"dtfel {args}: {r.returncode} {r.stderr}")
        return r

    return run
