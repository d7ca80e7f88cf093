"""Shared fixtures: the CLI binary the bindings are compared with."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def cli() -> Path:
    """The release build of the `trackride` CLI (built by .ci/run before pytest)."""
    path = Path(os.environ.get("TRACKRIDE_CLI", ROOT / "target" / "release" / "trackride"))
    if not path.is_file():
        pytest.fail(f"{path}: build the CLI first (cargo build --release -p trackride-cli)")
    return path


@pytest.fixture
def run_cli(cli, tmp_path):
    """Runs the CLI with `args`; returns its stdout (fails the test on a non-zero exit)."""

    def run(*args: str) -> str:
        p = subprocess.run([str(cli), *args], capture_output=True, text=True, cwd=tmp_path)
        assert p.returncode == 0, f"trackride {' '.join(args)}: exit {p.returncode}: {p.stderr}"
        return p.stdout

    return run
