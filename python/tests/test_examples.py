"""The examples: the Python PD gives the Rust plain-pd's result (examples/own-controller); the policy search improves the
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


def _own_controller_binary():
    explicit = os.environ.get("UAM_OWN_CONTROLLER")
    if explicit:
        return explicit
    for d in [os.environ.get("CARGO_TARGET_DIR"), str(ROOT / "target")]:
        if d:
            for profile in ("release", "debug"):
                p = Path(d) / profile / "own-controller"
                if p.is_file():
                    return str(p)
    return None


@pytest.mark.parametrize("name", ["cart-33kg"])
def test_python_pd_gives_the_rust_plain_pd_result(name, tmp_path):
    """On the 33 kg cart (the example's scenario; no rotor reaches a limit, so the Rust mixer's
    priorities never act and a plain clip is the same allocation)."""
    exe = _own_controller_binary()
    if exe is None:
        msg = "no own-controller example binary: cargo build --release -p own-controller"
        if os.environ.get("UAM_REQUIRE_CLI") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    pd = load("pd_controller")
    out = tmp_path / "rust"
    subprocess.run([exe, "run", scenario(name), "--controller", "plain-pd", "--out", str(out)],
                   capture_output=True, text=True, check=True)
    rust = pd.read_rust_out(out)
    r = uam.run(scenario(name), controller=pd.make(scenario(name)))
    mine = pd.summary_line(r)
    assert mine["outcome"] == rust["outcome"] and mine["rows"] == rust["rows"]
    # The two controllers differ in floating-point rounding only.
    assert abs(mine["moved_m"] - rust["moved_m"]) <= 0.001, (mine, rust)
    assert abs(mine["peak_tilt_deg"] - rust["peak_tilt_deg"]) <= 0.1, (mine, rust)


def test_policy_search_improves_the_cartpush_return():
    ps = load("policy_search")
    history, final = ps.search(generations=3, population=8, elite=3, seed=0)
    assert final > history[0][0] + 2.0, (history, final)
