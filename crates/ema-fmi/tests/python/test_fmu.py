"""The FMU against a real FMI host, FMPy: model description, the 1 mm step and the 40 s
profile in Co-Simulation and Model Exchange beside `ema simulate`, a parameter set through
FMI, and bad input answered with an FMI error status.

Agreement targets: the FMU runs the same equations, so FMPy and `ema simulate` differ only
by (a) the integrators' tolerances, (b) where the maxima are taken (FMPy's 1 ms output grid;
`ema simulate --json` also takes maxima at every accepted step, so it can only be larger),
and (c) in Co-Simulation, the input held over each 1 ms communication step (FMPy sets the
input at the start of each step) where the profile is a ramp. Each assertion's tolerance
says which of these it allows for.
"""

import math
import time as clock

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import STEP_INPUT, run_ema
from metrics import profile_metrics, relative_difference, step_metrics

RTOL = 1e-7
OUTPUTS = ["surface_position", "rod_position", "motor_current"]


def simulate(fmu_path, fmi_type, stop_time, signal, start_values=None, **options):
    return fmpy.simulate_fmu(
        fmu_path, fmi_type=fmi_type, stop_time=stop_time, output_interval=1e-3,
        input=signal, relative_tolerance=RTOL, output=OUTPUTS,
        start_values=start_values or {}, **options,
    )


def test_model_description_is_valid(fmu_path):
    problems = validate_fmu(fmu_path)
    assert problems == [], problems
    md = fmpy.read_model_description(fmu_path, validate=True)
    assert md.fmiVersion == "3.0"
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.numberOfContinuousStates == 14
    variables = {v.name: v for v in md.modelVariables}
    assert variables["position_command"].causality == "input"
    assert variables["position_command"].unit == "m"
    assert variables["external_force"].unit == "N"
    for name in ["rod_position", "surface_position", "motor_angle", "housing_position",
                 "motor_current", "voltage", "contact_force", "transmission_force",
                 "friction_torque"]:
        assert variables[name].causality == "output", name
    clearance = variables["prsm.clearance"]
    assert clearance.causality == "parameter" and clearance.unit == "m"
    assert float(clearance.start) == 2e-6
    assert variables["gear.efficiency"].max == "1.0"
    derivatives = [v for v in md.modelVariables if v.derivative is not None]
    assert len(derivatives) == 14


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_step_matches_ema_simulate(fmu_path, ema_binary, tmp_path, fmi_type):
    result = simulate(fmu_path, fmi_type, 2.0, STEP_INPUT)
    host = step_metrics(result["time"], result["surface_position"])
    summary, grid = run_ema(ema_binary, tmp_path, "step")
    on_grid = step_metrics(grid["time"], grid["surface_position"])
    print(f"\n{fmi_type} step: FMPy {host}\n  ema grid {on_grid}\n  ema --json "
          f"overshoot {summary['overshoot_percent']} residual {summary['residual_p2p_m']}")
    for name in host:
        # Same equations, same 1 ms grid, the step on a grid point: tolerances only.
        assert relative_difference(host[name], on_grid[name]) < 1e-5, name
        # `--json` maxima also see every accepted step: never below the grid's.
        assert relative_difference(host[name], summary[name]) < 1e-3, name


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_profile_matches_ema_simulate(fmu_path, ema_profile, profile_signal, fmi_type):
    started = clock.perf_counter()
    result = simulate(fmu_path, fmi_type, 40.0, profile_signal)
    elapsed = clock.perf_counter() - started
    command_time = profile_signal["time"]
    command = profile_signal["position_command"]

    def metrics(run):
        return profile_metrics(run["time"], run["rod_position"], run["motor_current"],
                               command_time, command)

    host = metrics(result)
    summary, linear_grid = ema_profile["linear"]
    _, held_grid = ema_profile["held"]
    linear, held = metrics(linear_grid), metrics(held_grid)
    print(f"\n{fmi_type} profile, {elapsed:.1f} s in FMPy: FMPy {host}"
          f"\n  ema, held command (grid) {held}\n  ema, linear command (grid) {linear}"
          f"\n  ema --json max_error_m {summary['max_error_m']} "
          f"peak_current_a {summary['peak_current_a']}")
    for name in host:
        print(f"  {name}: relative difference to ema held {relative_difference(host[name], held[name]):.2e}, "
              f"linear {relative_difference(host[name], linear[name]):.2e}, "
              f"--json {relative_difference(host[name], summary[name]):.2e}")
    # FMPy sets the input at each 1 ms communication point and holds it (in Model Exchange
    # too: its CVODE right-hand side does not re-apply the input), where ema interpolates the
    # ramp: the held command is a lag of up to 1 ms on a tracking error of ~2.5 ms of travel
    # at the steepest slope, so a fraction of a per cent against the linear command.
    for name in host:
        assert relative_difference(host[name], linear[name]) < 2e-2, name
        assert relative_difference(host[name], summary[name]) < 2e-2, name
    if fmi_type == "CoSimulation":
        # ema's own integrator on the command the FMU received: tolerances only.
        for name in host:
            assert relative_difference(host[name], held[name]) < 1e-4, name


def test_clearance_set_through_fmi(fmu_path, ema_binary, tmp_path):
    wide = simulate(fmu_path, "CoSimulation", 2.0, STEP_INPUT, {"prsm.clearance": 5e-5})
    narrow = simulate(fmu_path, "CoSimulation", 2.0, STEP_INPUT)
    wide_metrics = step_metrics(wide["time"], wide["surface_position"])
    narrow_metrics = step_metrics(narrow["time"], narrow["surface_position"])
    _, grid = run_ema(ema_binary, tmp_path, "step", "--set", "prsm.clearance=5e-5")
    reference = step_metrics(grid["time"], grid["surface_position"])
    print(f"\nclearance 5e-5 m: FMPy {wide_metrics}, ema {reference}; 2e-6 m: {narrow_metrics}")
    # The parameter reached the model: the FMU reproduces ema's run at that clearance …
    for name in wide_metrics:
        assert relative_difference(wide_metrics[name], reference[name]) < 1e-4, name
    # … and the wider dead zone lets the surface ring more (the article's clearance trend).
    assert wide_metrics["residual_p2p_m"] > 1.05 * narrow_metrics["residual_p2p_m"]
    assert wide_metrics["overshoot_percent"] > narrow_metrics["overshoot_percent"]


def test_bad_parameter_is_an_error_status(fmu_path):
    messages = []

    def logger(environment, status, category, message):
        messages.append((status, message.decode()))

    with pytest.raises(FMICallException) as failure:
        fmpy.simulate_fmu(fmu_path, fmi_type="CoSimulation", stop_time=0.01,
                          start_values={"prsm.lead": -1.0}, logger=logger)
    assert failure.value.status == 3  # fmi3Error
    assert any(status == 3 and "prsm.lead" in text for status, text in messages), messages


def test_nan_input_is_an_error_status_and_the_instance_lives_on(fmu_path):
    md = fmpy.read_model_description(fmu_path)
    variables = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = fmpy.extract(fmu_path)
    messages = []

    def logger(environment, status, category, message):
        messages.append((status, message.decode()))

    fmu = fmpy.fmi3.FMU3Slave(guid=md.guid, unzipDirectory=unzipped,
                              modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate(logMessage=logger)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    command = variables["position_command"]
    with pytest.raises(FMICallException) as failure:
        fmu.setFloat64([command], [math.nan])
    assert failure.value.status == 3
    assert any("position_command" in text for _, text in messages), messages
    # The FMU refused the value and kept running: a finite command is accepted and stepped.
    fmu.setFloat64([command], [1e-3])
    fmu.doStep(0.0, 0.05)
    assert fmu.getFloat64([variables["rod_position"]])[0] > 0.0
    with pytest.raises(FMICallException):
        fmu.doStep(0.05, -1.0)
    fmu.terminate()
    fmu.freeInstance()
