"""The parameter docstrings come from the parameters' declarations: each key's unit and range
as the library validates them."""

import pytest

import ema


def test_the_docstring_names_each_parameter_s_unit_and_range_from_its_declaration():
    doc = ema.Parameters.__doc__
    resistance = ema.Parameters.describe("motor.resistance")
    assert resistance["kind"] == "number"
    assert resistance["unit"] == "Ω"
    assert (resistance["min"], resistance["max"]) == (1e-6, 1e4)
    assert resistance["range"] == "from 1e-6 to 1e4"
    assert (
        "motor.resistance\n    Ω; winding resistance R; from 1e-6 to 1e4 [min 1e-6, max 1e4]\n"
        in doc
    )
    efficiency = ema.Parameters.describe("gear.efficiency")
    assert (efficiency["unit"], efficiency["min"], efficiency["max"]) == ("", None, 1.0)
    assert "gear.efficiency\n    -; gear efficiency η, in the direction of power flow; in (0, 1]" in doc
    sensor = ema.Parameters.describe("controller.position_sensor")
    assert (sensor["kind"], sensor["unit"], sensor["choices"]) == ("choice", None, ["motor", "lvdt"])
    for key in ema.Parameters.keys():
        described = ema.Parameters.describe(key)
        assert f"{key}\n    {described['description']}" in doc, key
    with pytest.raises(ema.EmaError, match="clearence"):
        ema.Parameters.describe("prsm.clearence")


def test_the_declared_bounds_are_where_the_set_refuses():
    p = ema.Parameters()
    resistance = ema.Parameters.describe("motor.resistance")
    p["motor.resistance"] = resistance["max"]
    assert p["motor.resistance"] == 1e4
    with pytest.raises(ema.EmaError, match=r"motor\.resistance.*from 1e-6 to 1e4 Ω"):
        p["motor.resistance"] = resistance["max"] * 10
    clearance = ema.Parameters.describe("prsm.clearance")
    with pytest.raises(ema.EmaError, match=r"prsm\.clearance.*>= 0 m"):
        p["prsm.clearance"] = clearance["min"] - 1e-9
