"""The FMU, in FMI 3.0 and in FMI 2.0, against a real FMI host, FMPy: model description, the
1 mm step and the 40 s profile in Co-Simulation and Model Exchange beside `ema simulate`, a
parameter set through FMI, and bad input answered with an FMI error status. Both versions
are thin layers over one instance, so every tolerance is the same for both.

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

from conftest import STEP_INPUT, co_simulation_slave, collecting_logger, run_ema
from metrics import profile_metrics, relative_difference, step_metrics

RTOL = 1e-7
OUTPUTS = ["surface_position", "rod_position", "motor_current"]


def simulate(fmu_path, fmi_type, stop_time, signal, start_values=None, **options):
    return fmpy.simulate_fmu(
        fmu_path, fmi_type=fmi_type, stop_time=stop_time, output_interval=1e-3,
        input=signal, relative_tolerance=RTOL, output=OUTPUTS,
        start_values=start_values or {}, **options,
    )


def test_model_description_is_valid(versioned_fmu):
    problems = validate_fmu(versioned_fmu)
    print(f"\nfmpy.validation.validate_fmu({versioned_fmu}): {problems}")
    assert problems == [], problems
    md = fmpy.read_model_description(versioned_fmu, validate=True)
    assert md.fmiVersion == ("2.0" if versioned_fmu.endswith("fmi2.fmu") else "3.0")
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.numberOfContinuousStates == 14
    variables = {v.name: v for v in md.modelVariables}
    assert variables["position_command"].causality == "input"
    assert variables["position_command"].unit == "m"
    assert variables["position_command"].displayUnit == "mm"
    assert variables["external_force"].unit == "N"
    for name in ["rod_position", "surface_position", "motor_angle", "housing_position",
                 "motor_current", "voltage", "contact_force", "transmission_force",
                 "friction_torque"]:
        assert variables[name].causality == "output", name
    clearance = variables["prsm.clearance"]
    assert clearance.causality == "parameter" and clearance.unit == "m"
    assert float(clearance.start) == 2e-6
    assert variables["gear.efficiency"].max == "1.0"
    assert variables["controller.position_gain"].variability == "tunable"
    assert variables["prsm.lead"].variability == "fixed"
    derivatives = [v for v in md.modelVariables if v.derivative is not None]
    assert len(derivatives) == 14
    # Every unit with its SI exponents, as FMPy reads them: N = kg·m·s⁻²,
    # N·m/A = kg·m²·s⁻²·A⁻¹; rpm is rad/s times 60/2π.
    units = {u.name: u for u in md.unitDefinitions}
    assert {v.unit for v in md.modelVariables if v.unit} <= set(units)
    newton, torque_constant = units["N"].baseUnit, units["N·m/A"].baseUnit
    assert (newton.kg, newton.m, newton.s, newton.A) == (1, 1, -2, 0)
    assert (torque_constant.kg, torque_constant.m, torque_constant.s,
            torque_constant.A) == (1, 2, -2, -1)
    rpm = {d.name: d for d in units["rad/s"].displayUnits}["rpm"]
    assert math.isclose(rpm.factor, 60 / (2 * math.pi), rel_tol=1e-15)
    assert math.isclose(units["°C"].baseUnit.offset, 273.15)


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_step_matches_ema_simulate(versioned_fmu, ema_binary, tmp_path, fmi_type):
    result = simulate(versioned_fmu, fmi_type, 2.0, STEP_INPUT)
    host = step_metrics(result["time"], result["surface_position"])
    summary, grid = run_ema(ema_binary, tmp_path, "step")
    on_grid = step_metrics(grid["time"], grid["surface_position"])
    print(f"\n{versioned_fmu} {fmi_type} step: FMPy {host}\n  ema grid {on_grid}\n  ema --json "
          f"overshoot {summary['overshoot_percent']} residual {summary['residual_p2p_m']}")
    for name in host:
        # Same equations, same 1 ms grid, the step on a grid point: tolerances only.
        assert relative_difference(host[name], on_grid[name]) < 1e-5, name
        # `--json` maxima also see every accepted step: never below the grid's.
        assert relative_difference(host[name], summary[name]) < 1e-3, name


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_profile_matches_ema_simulate(versioned_fmu, ema_profile, profile_signal, fmi_type):
    started = clock.perf_counter()
    result = simulate(versioned_fmu, fmi_type, 40.0, profile_signal)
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
    print(f"\n{versioned_fmu} {fmi_type} profile, {elapsed:.1f} s in FMPy: FMPy {host}"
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


def test_clearance_set_through_fmi(versioned_fmu, ema_binary, tmp_path):
    wide = simulate(versioned_fmu, "CoSimulation", 2.0, STEP_INPUT, {"prsm.clearance": 5e-5})
    narrow = simulate(versioned_fmu, "CoSimulation", 2.0, STEP_INPUT)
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


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_bad_parameter_is_an_error_status(versioned_fmu, fmi_type):
    messages, logger = collecting_logger()
    with pytest.raises(FMICallException) as failure:
        fmpy.simulate_fmu(versioned_fmu, fmi_type=fmi_type, stop_time=0.01,
                          start_values={"prsm.lead": -1.0}, logger=logger)
    assert failure.value.status == 3  # fmi3Error, fmi2Error
    errors = [text for status, text in messages if status == 3]
    print(f"\n{versioned_fmu} {fmi_type}, prsm.lead = -1: {errors}")
    # The variable, the value and what is allowed.
    assert any("prsm.lead" in e and "-1" in e and "allowed" in e for e in errors), messages
    # The host runs on: the same process simulates the same FMU.
    result = simulate(versioned_fmu, fmi_type, 0.2, STEP_INPUT)
    assert np.all(np.isfinite(result["rod_position"]))


def test_nan_input_is_an_error_status_and_the_instance_lives_on(versioned_fmu):
    messages, logger = collecting_logger()
    md, fmu, get_real, set_real = co_simulation_slave(versioned_fmu, logger)
    variables = {v.name: v.valueReference for v in md.modelVariables}
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    command = variables["position_command"]
    with pytest.raises(FMICallException) as failure:
        set_real([command], [math.nan])
    assert failure.value.status == 3
    assert any("position_command" in text for _, text in messages), messages
    # The FMU refused the value and kept running: a finite command is accepted and stepped.
    set_real([command], [1e-3])
    fmu.doStep(0.0, 0.05)
    assert get_real([variables["rod_position"]])[0] > 0.0
    with pytest.raises(FMICallException):
        fmu.doStep(0.05, -1.0)
    assert any("communicationStepSize = -1" in text for _, text in messages), messages
    fmu.terminate()
    fmu.freeInstance()


def test_tunable_and_fixed_parameters_during_the_run(versioned_fmu):
    """The same tunability in both versions: after initialisation a tunable gain changes the
    run and is range-checked at once, a fixed parameter is refused naming it, and the slave
    steps on after each refusal."""
    messages, logger = collecting_logger()
    md, fmu, get_real, set_real = co_simulation_slave(versioned_fmu, logger)
    variables = {v.name: v.valueReference for v in md.modelVariables}
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    set_real([variables["position_command"]], [1e-3])
    fmu.doStep(0.0, 0.05)
    with pytest.raises(FMICallException) as failure:
        set_real([variables["prsm.clearance"]], [5e-5])
    assert failure.value.status == 3
    assert "prsm.clearance" in messages[-1][1] and "cannot be set" in messages[-1][1], messages
    with pytest.raises(FMICallException):
        set_real([variables["controller.position_gain"]], [-1.0])
    assert "controller.position_gain" in messages[-1][1] and "-1" in messages[-1][1], messages
    # A lower position gain, set mid-run, slows the rod's approach to the command.
    set_real([variables["controller.position_gain"]], [1e4])
    rod = variables["rod_position"]
    before = get_real([rod])[0]
    fmu.doStep(0.05, 0.05)
    slow = get_real([rod])[0] - before
    fmu.terminate()
    fmu.freeInstance()
    _, reference, get_reference, set_reference = co_simulation_slave(versioned_fmu, logger)
    reference.enterInitializationMode()
    reference.exitInitializationMode()
    set_reference([variables["position_command"]], [1e-3])
    reference.doStep(0.0, 0.05)
    start = get_reference([rod])[0]
    assert start == pytest.approx(before, rel=1e-12)
    reference.doStep(0.05, 0.05)
    fast = get_reference([rod])[0] - start
    print(f"\n{versioned_fmu}: rod travel over 50 ms after the gain change {slow:.3e} m, "
          f"at the default gain {fast:.3e} m")
    assert 0 < slow < fast
    reference.terminate()
    reference.freeInstance()
