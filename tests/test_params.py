"""Parameter sets: presets, readings, files, and one test per malformed field."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from conftest import DELETE, set_field

import backhoe
from backhoe.model import params, presets
from backhoe.model.chain import from_params
from backhoe.model.consistency import chain_findings


def _good() -> dict:
    return presets.patel2014()



BAD_CASES = [  # (field path, value, message fragment)
    ("links.boom.mass", DELETE, r"links\.boom\.mass: got missing, expected a value"),
    ("links.arm.colour", "red", r"links\.arm\.colour: got 'red', expected no such field"),
    ("colour", "red", r"colour: got 'red', expected no such field"),
    ("links.bucket.mass", "heavy", r"links\.bucket\.mass: got 'heavy', expected a number"),
    ("links.bucket.mass", True, r"links\.bucket\.mass: got True, expected a number"),
    ("links.boom.mass", float("nan"), r"links\.boom\.mass: got nan, expected a finite number"),
    ("links.boom.inertia.izz", float("inf"), r"links\.boom\.inertia\.izz: got inf, expected a finite number"),
    ("links.boom.mass", 0.0, r"links\.boom\.mass: got 0\.0, expected a number > 0"),
    ("links.arm.mass", -3.0, r"links\.arm\.mass: got -3\.0, expected a number > 0"),
    ("links.arm.length", 0.0, r"links\.arm\.length: got 0\.0, expected a number > 0"),
    ("links.arm.com", [0.1, 0.2], r"links\.arm\.com: got \[0\.1, 0\.2\], expected a list of 3 numbers"),
    ("links.arm.com", [0.1, "x", 0.0], r"links\.arm\.com\[1\]: got 'x', expected a number"),
    ("links.arm.joint_limits.upper", -3.2, r"links\.arm\.joint_limits\.upper: got -3\.2, expected a number > lower"),
    ("links.arm.joint_limits.velocity", 0.0, r"velocity: got 0\.0, expected a number > 0"),
    ("reading.com_from", "middle", r"reading\.com_from: got 'middle', expected one of"),
    ("reading.inertia_about", "joint", r"reading\.inertia_about: got 'joint', expected one of"),
    ("format", "backhoe-params/0", r"format: got 'backhoe-params/0'"),
    ("gravity", -9.81, r"gravity: got -9\.81, expected a number > 0"),
    ("boom_foot", [0.2], r"boom_foot: got \[0\.2\], expected a list of 2 numbers"),
    ("links", [], r"links: got \[\], expected an object"),
]


@pytest.mark.parametrize("field, value, message", BAD_CASES, ids=[c[0] + ":" + repr(c[1])[:12] for c in BAD_CASES])
def test_malformed_field_is_an_error_naming_it(field, value, message):
    data = set_field(_good(), field, value)
    with pytest.raises(backhoe.ParameterError, match=message) as info:
        params.from_dict(data)
    assert info.value.field.startswith(field)


def test_parameter_error_through_a_file(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(set_field(_good(), "links.boom.mass", -1)))
    with pytest.raises(backhoe.ParameterError, match="links.boom.mass"):
        backhoe.load_model(params=path)


def test_missing_file(tmp_path):
    with pytest.raises(backhoe.ParameterFileError, match="no such file"):
        params.load(tmp_path / "absent.json")


def test_file_that_is_not_json(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"format": "backhoe-params/1",')
    with pytest.raises(backhoe.ParameterFileError, match="not valid JSON .* line 1"):
        params.load(path)


def test_file_round_trip(tmp_path):
    preset = presets.preset("patel2014")
    path = tmp_path / "p.json"
    path.write_text(params.dumps(preset))
    assert params.load(path) == preset


def test_unknown_preset_lists_the_available_ones():
    with pytest.raises(backhoe.UnknownNameError, match="patel2014, patel2014-literal"):
        presets.preset("koivo1996")


def test_literal_preset_has_the_printed_values():
    literal = presets.preset("patel2014-literal")
    for name, row in presets.TABLE_I.items():
        link = literal.links[name]
        assert link.com[:2] == row["com"] and link.inertia[2] == row["izz"] and link.mass == row["mass"]


def test_readings_convert_to_the_same_body():
    # Hand calculation for the literal boom: COM from the boom foot is a2 + x̄;
    # Izz about the COM is Izz - m(x̄² + ȳ²) (parallel axes).
    literal = presets.preset("patel2014-literal")
    m, com, inertia = params.neutral_inertials(literal)[1]
    row = presets.TABLE_I["boom"]
    x_bar, y_bar = row["com"]
    np.testing.assert_allclose(com, [row["length"] + x_bar, 0.0, y_bar])
    np.testing.assert_allclose(inertia[1, 1], row["izz"] - row["mass"] * (x_bar ** 2 + y_bar ** 2))
    back = params.to_reading(params.to_reading(literal, params.Reading()), literal.reading)
    for name in params.LINK_NAMES:
        np.testing.assert_allclose(back.links[name].com, literal.links[name].com, atol=1e-14)
        np.testing.assert_allclose(back.links[name].inertia, literal.links[name].inertia, atol=1e-13)


def test_physical_preset_is_consistent_and_literal_is_not():
    assert chain_findings(from_params(presets.preset("patel2014"))) == []
    findings = chain_findings(from_params(presets.preset("patel2014-literal")))
    assert {f.link for f in findings} == {"boom_link", "bucket_link"}
    assert all("not positive definite" in f.condition for f in findings)


def test_triangle_inequality_is_reported():
    data = _good()
    data["links"]["arm"]["inertia"].update({"ixx": 0.1, "iyy": 0.1, "izz": 5.0})
    findings = chain_findings(from_params(params.from_dict(data)))
    assert [(f.link, f.condition) for f in findings] == [("arm_link", "triangle inequality I1 + I2 >= I3 violated")]


def test_presets_are_independent_copies():
    first = presets.patel2014()
    first["links"]["boom"]["mass"] = 1.0
    assert presets.patel2014()["links"]["boom"]["mass"] == 51.664
    assert copy.deepcopy(presets.patel2014()) == presets.patel2014()
