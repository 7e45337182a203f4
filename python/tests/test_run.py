"""`uam.run`: the same run as the CLI's `uam run`, bit for bit, and its errors."""

import csv
import os
import json
import math

import numpy as np
import pytest

import uam
from conftest import PAPER_SCENARIOS, run_cli, scenario


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def bits(x: float) -> int:
    return int(np.float64(x).view(np.int64))


@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_run_matches_the_cli_bit_for_bit(name, uam_cli, tmp_path):
    out = tmp_path / name
    p = run_cli(uam_cli, ["run", scenario(name), "--out", str(out)])
    assert p.returncode == 0, p.stderr
    r = uam.run(scenario(name))
    with open(out / "summary.json") as f:
        cli_summary = json.load(f)
    py_summary = r.summary
    for s in (cli_summary, py_summary):
        assert isinstance(s.pop("wall_time_s"), float)
    assert py_summary == cli_summary
    header, rows = read_csv(out / "log.csv")
    assert list(r.log) == header == uam.log_columns()
    assert len(rows) > 100
    for j, col in enumerate(header):
        a = r.log[col]
        assert a.shape == (len(rows),), col
        want = [float(row[j]) for row in rows]
        if a.dtype.kind == "i":
            assert a.tolist() == [int(w) for w in want], col
        else:
            # Bit for bit (NaN compared by its bits too).
            got = [bits(x) for x in a]
            assert got == [bits(w) for w in want], col


def test_seed_and_controller_arguments_match_the_cli_flags(uam_cli, tmp_path):
    out = tmp_path / "o"
    p = run_cli(uam_cli, ["run", scenario("cart-33kg"), "--out", str(out), "--seed", "7",
                          "--controller", "pd", "--duration-s", "4"])
    assert p.returncode in (0, 3), p.stderr
    r = uam.run(scenario("cart-33kg"), controller="pd", seed=7, duration_s=4.0)
    with open(out / "summary.json") as f:
        s = json.load(f)
    s.pop("wall_time_s")
    mine = r.summary
    mine.pop("wall_time_s")
    assert mine == s
    assert mine["controller"] == "pd" and mine["seed"] == 7


def test_must_show_one_liner():
    assert uam.run(scenario("cart-42kg"))["outcome"] == "completed"


def test_overrides_change_the_run_and_name_bad_keys():
    base = uam.run(scenario("cart-33kg"), duration_s=4.0)
    farther = uam.run(scenario("cart-33kg"), duration_s=4.0,
                      overrides={"structure.position_m": [1.05, 0.0], "structure.mass_kg": 60.0})
    assert base.log["t_s"].shape == farther.log["t_s"].shape
    assert base.log["structure_x_m"][0] == 1.0 and farther.log["structure_x_m"][0] == 1.05
    # The face 5 cm farther: the pad reaches it later.
    assert farther["first_contact_s"] > base["first_contact_s"]
    with pytest.raises(uam.ScenarioError, match="structure.mas_kg"):
        uam.run(scenario("cart-33kg"), overrides={"structure.mas_kg": 60.0})
    with pytest.raises(uam.ScenarioError, match="mass_kg"):
        uam.run(scenario("cart-33kg"), overrides={"structure.mass_kg": -1.0})
    with pytest.raises(TypeError, match="overrides"):
        uam.run(scenario("cart-33kg"), overrides={"structure.mass_kg": object()})


def test_same_overrides_same_run():
    a = uam.run(scenario("door-95cm"), duration_s=2.0, overrides={"sensors.mocap.latency_s": 0.01})
    b = uam.run(scenario("door-95cm"), duration_s=2.0, overrides={"sensors.mocap.latency_s": 0.01})
    for k in a.log:
        assert np.array_equal(a.log[k], b.log[k], equal_nan=True), k


def test_bad_arguments_are_python_exceptions():
    with pytest.raises(uam.ScenarioError, match="no-such-file"):
        uam.run("no-such-file.toml")
    with pytest.raises(uam.ScenarioError, match="unknown controller"):
        uam.run(scenario("wall"), controller="nope")
    with pytest.raises(uam.ScenarioError, match="duration_s"):
        uam.run(scenario("wall"), duration_s=math.nan)
    with pytest.raises(uam.ScenarioError, match="duration_s"):
        uam.run(scenario("wall"), duration_s=-1.0)
    with pytest.raises(OverflowError):
        uam.run(scenario("wall"), seed=-1)


def test_controller_names():
    names = uam.controller_names()
    assert "dob" in names and "pd" in names and "dob-paper" in names


def test_an_unknown_key_in_a_scenario_file_is_named(tmp_path):
    text = open(scenario("wall")).read() + "\nspeed_limit = 3\n"
    p = tmp_path / "scenarios"
    p.mkdir()
    (p / "bad.toml").write_text(text)
    with pytest.raises(uam.ScenarioError, match="speed_limit"):
        uam.run(str(p / "bad.toml"))


def test_shipped_scenarios_run_without_the_repository(tmp_path, monkeypatch):
    import uam._uam as ext

    d = ext.write_shipped(str(tmp_path))
    assert sorted(uam.scenario_names()) == sorted(f[:-5] for f in os.listdir(d))
    r = uam.run(os.path.join(d, "wall.toml"), duration_s=1.0)
    assert r["outcome"] == "completed"
    with pytest.raises(uam.ScenarioError, match="unknown name"):
        uam.scenario("no-such")
