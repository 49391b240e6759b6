"""The FMU of a model file (`ema fmu --model`) in FMPy, for the redundant pair and the direct
drive: its states are the model's (as many as `ema modes --model` finds eigenvalues, under
the names of `ema simulate --model --out`), the 1 mm step's rod trace is `ema simulate
--model --scenario step`'s in Co-Simulation and Model Exchange, a scoped start value acts as
`ema simulate --set` does on that instance only, and what the FMU cannot run is an FMI
error naming the key, after which the host runs on.

Agreement targets (the same equations on both sides, so integration error only): ema runs
TR-BDF2 at rtol 1e-7, atol 1e-10 on the rod's ~1 mm, a local error bound of ~1e-10 m.
Co-Simulation runs the same TR-BDF2 at the same tolerances, stopping at every 1 ms
communication point: its trace may differ by a few such errors, bounded here by 1e-9 m (1e-6
of the step). Model Exchange is FMPy's CVODE (variable-order BDF, its own error control) at
rtol 1e-7: bounded by 1e-8 m (1e-5 of the step). The clearance change the start value makes
moves the rods by ~1e-4 m, at least four orders of magnitude above either bound.
"""

import json
import shutil
import subprocess

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import (STEP_INPUT, VERSIONS, co_simulation_slave, collecting_logger,
                      held_profile_csv, model_path, run_ema, write_model_fmu)
from metrics import profile_metrics, relative_difference

RTOL = 1e-7
BOUND_M = {"CoSimulation": 1e-9, "ModelExchange": 1e-8}
# The model, its state count (`Model::state_count`), and the rod of its (first) chain.
MODELS = [("redundant_pair.toml", 26, "left.rod_position"),
          ("direct_drive.toml", 14, "rod_position")]


@pytest.fixture(scope="module", params=list(VERSIONS), ids=["fmi3", "fmi2"])
def model_fmus(ema_binary, library_path, tmp_path_factory, request):
    """Each model's FMU in one FMI version (every test of the module runs for both)."""
    directory = tmp_path_factory.mktemp("model-fmus")
    return {model: write_model_fmu(ema_binary, library_path, model, directory / f"{model}.fmu",
                                   *VERSIONS[request.param])
            for model, _, _ in MODELS}


def on_grid(result):
    """FMPy's result with one sample per time: Model Exchange also records the instant before
    the step's input event (the states are continuous, so either sample is the same)."""
    _, last = np.unique(result["time"][::-1], return_index=True)
    return result[::-1][last]


def simulate(fmu, fmi_type, outputs, start_values=None):
    return on_grid(fmpy.simulate_fmu(
        fmu, fmi_type=fmi_type, stop_time=2.0, output_interval=1e-3, input=STEP_INPUT,
        relative_tolerance=RTOL, output=outputs, start_values=start_values or {},
    ))


def largest_difference(result, grid, name):
    assert len(result) == len(grid) == 2001
    assert np.allclose(result["time"], grid["time"], rtol=0.0, atol=1e-9)
    return float(np.max(np.abs(result[name] - grid[name])))


@pytest.mark.parametrize("model,states,rod", MODELS)
def test_the_states_are_the_model_s(model_fmus, ema_binary, tmp_path, model, states, rod):
    fmu = model_fmus[model]
    problems = validate_fmu(fmu)
    md = fmpy.read_model_description(fmu, validate=True)
    print(f"\n{model} FMI {md.fmiVersion}: fmpy.validation.validate_fmu: {problems}")
    assert problems == []
    modes = json.loads(subprocess.run(
        [str(ema_binary), "modes", "--model", model_path(model), "--keep-inert-states",
         "--json"], check=True, capture_output=True, text=True,
    ).stdout)
    eigenvalues = 2 * len(modes["closed_loop"]) + len(modes["real_poles"]["closed_loop"])
    derivatives = [v for v in md.modelVariables if v.derivative is not None]
    print(f"\n{model}: {md.numberOfContinuousStates} states in the FMU, {eigenvalues} "
          f"eigenvalues from `ema modes --model --keep-inert-states`")
    assert md.numberOfContinuousStates == len(derivatives) == eigenvalues == states
    # Under the names and in the order of `ema simulate --model --out`'s state columns.
    _, grid = run_ema(ema_binary, tmp_path, "step", "--model", model_path(model))
    assert [v.derivative.name for v in derivatives] == list(grid.dtype.names[1:states + 1])
    variables = {v.name: v for v in md.modelVariables}
    assert variables[rod].causality == "output"
    assert variables["position_command"].causality == "input"


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("model,states,rod", MODELS)
def test_the_step_is_ema_simulate_s(model_fmus, ema_binary, tmp_path, model, states, rod,
                                    fmi_type):
    result = simulate(model_fmus[model], fmi_type, [rod, "surface_position"])
    _, grid = run_ema(ema_binary, tmp_path, "step", "--model", model_path(model))
    differences = {name: largest_difference(result, grid, name)
                   for name in [rod, "surface_position"]}
    print(f"\n{model} {fmi_type}: largest |FMPy - ema simulate| on the 1 ms grid "
          f"{differences} m; rod peak FMPy {result[rod].max():.12e} m, "
          f"ema {grid[rod].max():.12e} m")
    assert grid[rod].max() > 1e-3  # the rod follows the step (and overshoots)
    for name, difference in differences.items():
        assert difference < BOUND_M[fmi_type], name


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_the_profile_is_ema_simulate_s(model_fmus, ema_binary, profile_signal, tmp_path,
                                       fmi_type):
    """The 40 s profile on both chains of the pair, with the reference's tolerances
    (test_fmu.py): against ema's linear command within 2 % (FMPy holds the input over each
    1 ms step), and in Co-Simulation against ema on that held command within 1e-4."""
    model = "redundant_pair.toml"
    outputs = [f"{side}.{name}" for side in ["left", "right"]
               for name in ["rod_position", "motor_current"]]
    result = fmpy.simulate_fmu(
        model_fmus[model], fmi_type=fmi_type, stop_time=40.0, output_interval=1e-3,
        input=profile_signal, relative_tolerance=RTOL, output=outputs)
    (tmp_path / "linear").mkdir()
    (tmp_path / "held").mkdir()
    summary, linear = run_ema(ema_binary, tmp_path / "linear", "profile", "--model",
                              model_path(model))
    held_file = held_profile_csv(profile_signal, tmp_path / "held-profile.csv")
    _, held = run_ema(ema_binary, tmp_path / "held", "profile", "--model", model_path(model),
                      "--profile", str(held_file))
    for side in ["left", "right"]:
        def metrics(run):
            return profile_metrics(run["time"], run[f"{side}.rod_position"],
                                   run[f"{side}.motor_current"], profile_signal["time"],
                                   profile_signal["position_command"])

        host, on_linear, on_held = metrics(result), metrics(linear), metrics(held)
        print(f"\n{model} {side} {fmi_type} profile: FMPy {host}\n  ema linear {on_linear}"
              f"\n  ema held {on_held}\n  ema --json {summary['chains'][side]}")
        for name in host:
            assert relative_difference(host[name], on_linear[name]) < 2e-2, name
            assert relative_difference(host[name], summary["chains"][side][name]) < 2e-2, name
            if fmi_type == "CoSimulation":
                assert relative_difference(host[name], on_held[name]) < 1e-4, name


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_a_scoped_start_value_acts_as_ema_simulate_set(model_fmus, ema_binary, tmp_path,
                                                       fmi_type):
    model = "redundant_pair.toml"
    rods = ["left.rod_position", "right.rod_position"]
    md = fmpy.read_model_description(model_fmus[model])
    clearance = {v.name: v for v in md.modelVariables}["right.prsm.clearance"]
    assert clearance.causality == "parameter" and clearance.unit == "m"
    assert float(clearance.start) == 2e-6
    result = simulate(model_fmus[model], fmi_type, rods, {"right.prsm.clearance": 5e-5})
    (tmp_path / "set").mkdir()
    (tmp_path / "default").mkdir()
    _, wide = run_ema(ema_binary, tmp_path / "set", "step", "--model", model_path(model),
                      "--set", "right.prsm.clearance=5e-5")
    _, narrow = run_ema(ema_binary, tmp_path / "default", "step", "--model", model_path(model))
    for rod in rods:
        agreement = largest_difference(result, wide, rod)
        effect = largest_difference(narrow, wide, rod)
        print(f"\n{fmi_type} right.prsm.clearance = 5e-5 m, {rod}: |FMPy - ema --set| "
              f"{agreement:.3e} m; |ema --set - ema default| {effect:.3e} m")
        assert agreement < BOUND_M[fmi_type], rod
        assert effect > 1e3 * BOUND_M[fmi_type], rod
    # The key is the right chain's: the left one kept 2e-6 m, so the chains now differ.
    asymmetry = float(np.max(np.abs(result["left.rod_position"] - result["right.rod_position"])))
    print(f"  |left - right| {asymmetry:.3e} m")
    assert asymmetry > 1e2 * BOUND_M[fmi_type]


def test_the_thermal_switch_of_one_instance_is_refused_and_the_host_runs_on(model_fmus):
    fmu = model_fmus["redundant_pair.toml"]
    messages, logger = collecting_logger()
    with pytest.raises(FMICallException) as failure:
        fmpy.simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=0.01, logger=logger,
                          start_values={"left.thermal.enabled": True})
    assert failure.value.status == 3  # fmi3Error, fmi2Error
    errors = [text for status, text in messages if status == 3]
    assert any("left.thermal.enabled = true" in e for e in errors), errors
    # The same process goes on to run the same FMU.
    result = simulate(fmu, "CoSimulation", ["left.rod_position"])
    assert result["left.rod_position"][-1] > 0.9e-3


def test_an_unknown_scoped_key_in_the_resources_is_refused_and_the_host_runs_on(model_fmus):
    fmu = model_fmus["redundant_pair.toml"]
    unzipped = fmpy.extract(fmu)
    shipped = f"{unzipped}/resources/model.toml"
    with open(shipped) as f:
        text = f.read()
    right = text.index("[sets.right.prsm]")
    tampered = text[:right] + text[right:].replace("clearance =", "clearence =", 1)
    with open(shipped, "w") as f:
        f.write(tampered)
    messages, logger = collecting_logger()
    with pytest.raises(Exception, match="Failed to instantiate"):
        co_simulation_slave(fmu, logger, unzipped)
    text = " ".join(message for _, message in messages)
    print(f"\ninstantiation refused: {text}")
    assert "clearence" in text and "clearance" in text, messages
    shutil.rmtree(unzipped)
    # The same process goes on to run the FMU as shipped.
    result = simulate(fmu, "CoSimulation", ["right.rod_position"])
    assert result["right.rod_position"][-1] > 0.9e-3
