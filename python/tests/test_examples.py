"""The examples: the Python PD gives the Rust plain_pd's result; the policy search improves the
CartPush return."""

import importlib.util
import os
import subprocess
from pathlib import Path

import pytest

import uam
from conftest import ROOT, scenario


def load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / "python" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _plain_pd_binary():
    explicit = os.environ.get("UAM_PLAIN_PD")
    if explicit:
        return explicit
    for d in [os.environ.get("CARGO_TARGET_DIR"), str(ROOT / "target")]:
        if d:
            for profile in ("release", "debug"):
                p = Path(d) / profile / "examples" / "plain_pd"
                if p.is_file():
                    return str(p)
    return None


@pytest.mark.parametrize("name", ["cart-33kg"])
def test_python_pd_gives_the_rust_plain_pd_result(name):
    """On the 33 kg cart (the example's scenario; no rotor reaches a limit, so the Rust mixer's
    priorities never act and a plain clip is the same allocation)."""
    exe = _plain_pd_binary()
    if exe is None:
        msg = "no plain_pd example binary: cargo build --release -p uam-run --example plain_pd"
        if os.environ.get("UAM_REQUIRE_CLI") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    pd = load("pd_controller")
    line = subprocess.run([exe, scenario(name)], capture_output=True, text=True, check=True).stdout
    rust = pd.parse_rust_line(line)
    r = uam.run(scenario(name), controller=pd.make(scenario(name)))
    mine = pd.summary_line(r)
    assert mine["outcome"] == rust["outcome"] and mine["rows"] == rust["rows"]
    # The Rust line rounds to 1 mm and 0.1 deg; the two controllers differ in rounding only.
    assert abs(mine["moved_m"] - rust["moved_m"]) <= 0.0015, (mine, rust)
    assert abs(mine["peak_tilt_deg"] - rust["peak_tilt_deg"]) <= 0.15, (mine, rust)


def test_policy_search_improves_the_cartpush_return():
    ps = load("policy_search")
    history, final = ps.search(generations=3, population=8, elite=3, seed=0)
    assert final > history[0][0] + 2.0, (history, final)
