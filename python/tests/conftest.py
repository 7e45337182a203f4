"""Shared fixtures: the repository's root, its scenarios, and the `uam` CLI for the comparisons."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
PAPER_SCENARIOS = ["cart-33kg", "cart-42kg", "wall", "door-85cm", "door-95cm"]


def scenario(name: str) -> str:
    return str(SCENARIOS / f"{name}.toml")


def _find_cli() -> str | None:
    explicit = os.environ.get("UAM_BIN")
    if explicit:
        return explicit
    for d in [os.environ.get("CARGO_TARGET_DIR"), str(ROOT / "target")]:
        if d:
            for profile in ("release", "debug"):
                p = Path(d) / profile / "uam"
                if p.is_file():
                    return str(p)
    return shutil.which("uam")


@pytest.fixture(scope="session")
def uam_cli() -> str:
    """The `uam` binary (UAM_BIN, else $CARGO_TARGET_DIR or target/, release then debug).

    Without one the comparisons are skipped, unless UAM_REQUIRE_CLI=1 (CI), where that fails."""
    cli = _find_cli()
    if cli is None or not Path(cli).is_file():
        msg = "no uam binary: build it with `cargo build --release -p uam-cli` or set UAM_BIN"
        if os.environ.get("UAM_REQUIRE_CLI") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return cli


def run_cli(cli: str, args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([cli, *args], cwd=ROOT, capture_output=True, text=True)
