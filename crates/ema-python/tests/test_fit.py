"""``ema.fit``: a trace the model made at a shifted parameter, given as a dict of arrays, a
CSV path or a DataFrame, fitted back; bad traces and keys refused with the library's reason."""

import numpy as np
import pytest

import ema

TRUE_FACTOR = 1.5
KEY = "motor.viscous_friction"


@pytest.fixture(scope="module")
def trace():
    """The first 3 s of the profile at the shifted key, by TR-BDF2 at the fit's tolerances
    divided by a hundred, sampled at 1 ms: the columns a rig would log."""
    truth = ema.Parameters()
    truth[KEY] = truth[KEY] * TRUE_FACTOR
    run = ema.simulate(truth, "profile", method="trbdf2", rtol=1e-8, atol=1e-11)
    rows = 3001
    columns = {"time_s": run.time[:rows]}
    for name in ("position_command", "rod_position", "motor_current"):
        columns[name] = run[name][:rows]
    return truth[KEY], columns


def test_a_dict_of_arrays_is_fitted_back_to_the_true_value(trace):
    true_value, columns = trace
    result = ema.fit(columns, [KEY])
    assert result["converged"], result["stop_reason"]
    estimate = result["estimates"][KEY]
    assert abs(estimate["value"] / true_value - 1.0) < 0.01
    assert estimate["start"] == ema.Parameters()[KEY]
    assert estimate["ci95_low"] < estimate["value"] < estimate["ci95_high"]
    assert result["correlation"]["keys"] == [KEY]
    assert set(result["residual_rms"]) == {"rod_position", "motor_current"}
    assert isinstance(result["time"], np.ndarray) and len(result["time"]) == 3001
    for name in ("rod_position", "motor_current"):
        assert isinstance(result["fitted"][name], np.ndarray)
        np.testing.assert_array_equal(result["measured"][name], columns[name])
    assert result["params"][KEY] == estimate["value"]
    assert result["iterations"] > 0 and result["simulations"] > 0
    assert result["wall_time_s"] > 0


def test_a_csv_path_and_bounds_give_the_dicts_estimate(trace, tmp_path):
    _, columns = trace
    names = list(columns)
    path = tmp_path / "trace.csv"
    table = np.column_stack([columns[n] for n in names])
    # 17 significant digits: every value reads back to the bit.
    np.savetxt(path, table, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    base = ema.Parameters()[KEY]
    bounds = (base / 10, base * 10)
    from_path = ema.fit(path, {KEY: bounds}, channels=["rod_position", "motor_current"])
    from_dict = ema.fit(columns, [KEY])
    assert from_path["estimates"][KEY]["value"] == from_dict["estimates"][KEY]["value"]
    assert from_path["estimates"][KEY]["bounds"] == pytest.approx(bounds)


def test_a_dataframe_is_read_by_its_columns(trace):
    pandas = pytest.importorskip("pandas")
    _, columns = trace
    frame = pandas.DataFrame(columns)
    result = ema.fit(frame, [KEY], channels=["rod_position"])
    assert list(result["residual_rms"]) == ["rod_position"]
    assert result["converged"]


def test_bad_traces_and_keys_are_refused_with_the_reason(trace):
    _, columns = trace
    with_nan = dict(columns)
    with_nan["rod_position"] = columns["rod_position"].copy()
    with_nan["rod_position"][5] = np.nan
    cases = [
        (with_nan, [KEY], "column `rod_position`: value NaN is not finite"),
        ({k: v for k, v in columns.items() if k != "time_s"}, [KEY], "a column `time_s`"),
        (
            {**columns, "time_s": columns["time_s"][::-1].copy()},
            [KEY],
            "does not increase",
        ),
        (columns, ["motor.viscous_frictoin"], "did you mean `motor.viscous_friction`?"),
        (columns, {KEY: (1.0, 2.0)}, "bounds that hold the start"),
    ]
    for data, keys, expected in cases:
        with pytest.raises(ema.EmaError, match=expected.replace("?", r"\?").replace("(", r"\(")):
            ema.fit(data, keys)
    with pytest.raises(ema.EmaError, match="a path to a CSV, a dict of arrays"):
        ema.fit(42, [KEY])
