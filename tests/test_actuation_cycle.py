"""``backhoe cycle`` on models with actuators: the cylinder columns, the JSON summary, the plot."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import backhoe
from backhoe.cli import main
from backhoe.model import presets


def _run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_cycle_csv_cylinder_columns_are_the_cylinder_forces(tmp_path, capsys):
    path = tmp_path / "cycle.csv"
    code, out, err = _run(["cycle", "--samples", "40", "--methods", "newton_euler", "--csv", str(path),
                           "--format", "json"], capsys)
    assert code == 0, err
    with open(path, newline="") as stream:
        rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]
    bh = backhoe.load_model("patel2014")
    q = np.array([[r[f"q_{j}"] for j in bh.joint_names] for r in rows])
    v = np.array([[r[f"v_{j}"] for j in bh.joint_names] for r in rows])
    a = np.array([[r[f"a_{j}"] for j in bh.joint_names] for r in rows])
    force = np.array([[r["Fx"], r["Fy"], r["Fz"]] for r in rows])
    expected = backhoe.cylinder_forces(bh, q, v, a, tip_force=force, method="force_balance")
    got = np.array([[r["F_boom"], r["F_arm"], r["F_bucket"]] for r in rows])
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.max(np.abs(expected)))
    area_rod = np.pi * (0.075 ** 2 - 0.040 ** 2) / 4
    pulling = got[:, 0] < 0
    np.testing.assert_allclose([r["p_rod_boom"] for r in rows if r["F_boom"] < 0], -got[pulling, 0] / area_rod)
    summary = json.loads(out)["cylinders"]
    assert summary["method"] == "newton_euler" and summary["findings"] == []
    assert summary["cylinders"]["boom"]["peak_pressure_over_working"] < 1.0
    # the peak force includes the breakout instant (Table I's state and load), between two samples here
    from backhoe.paper.state import PAPER_A, PAPER_Q, PAPER_V
    from backhoe.soil import PAPER_LOAD, soil_force_at
    at_breakout = backhoe.cylinder_forces(bh, PAPER_Q, PAPER_V, PAPER_A, soil_force_at(bh.chain, PAPER_Q, PAPER_LOAD))
    assert summary["cylinders"]["boom"]["peak_force_N"] == pytest.approx(at_breakout[0], rel=1e-12)
    assert summary["cylinders"]["boom"]["peak_force_time_s"] == 7.54


@pytest.mark.slow  # a PNG through matplotlib
def test_cycle_of_a_boreless_machine_has_forces_only(tmp_path, capsys):
    path, png = tmp_path / "cycle.csv", tmp_path / "cycle.png"
    code, out, err = _run(["cycle", "--preset", "exactmpc", "--samples", "30", "--methods", "newton_euler",
                           "--csv", str(path), "--plot", str(png)], capsys)
    assert code == 0, err
    header = path.read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[-3:] == ["F_boom", "F_arm", "F_bucket"] and not any(h.startswith("p_") for h in header)
    assert "no bore declared" in out
    assert "boom cylinder out of stroke" in out  # the paper's cycle lowers the boom below exactmpc's limit
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_a_cycle_pose_the_linkage_cannot_take_is_a_note_not_a_crash():
    """Along a cycle the torques stand even where the four-bar cannot close; the cylinders say why they are missing."""
    from types import SimpleNamespace

    from backhoe.model import params
    from backhoe.reports import cycle_actuators
    data = params.to_dict(presets.preset("exactmpc"))
    data["actuators"]["four_bar"]["length_HK"] = 0.22  # cannot close at bucket angles 1.38..1.60 rad
    data["actuators"]["cylinders"]["bucket"].update(retracted_length=0.80, extended_length=1.30)
    bh = backhoe.load_model(params=params.from_dict(data))
    q = np.zeros((3, 4))
    q[:, 3] = [0.0, 1.5, 0.2]
    tally = cycle_actuators.cylinder_tally(bh, ("newton_euler",), samples=1003, stride=1)
    chunk = SimpleNamespace(first=1000, time=np.zeros(3), q=q, tau={"newton_euler": np.ones((3, 4))})
    assert tally.add(chunk) is None  # no cylinder columns for these rows
    act = tally.result({})
    assert isinstance(act, str) and "sample 1001: bucket = 1.5 rad" in act  # numbered in the whole cycle
    assert cycle_actuators.summary(act) == {"error": act}
    assert "cylinders not evaluated along the cycle" in cycle_actuators.table_text(act)
    assert cycle_actuators.plottable(act) is None
