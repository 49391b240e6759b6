"""The FMU in a native co-simulation engine, ecos (PyPI `ecospy`: the C++ engine as a shared
library with a Python API), beside `ema simulate`: the 1 mm step and the 40 s profile of the
reference FMU, and the step of the redundant pair's FMU (`ema fmu --model`), all in
Co-Simulation at a 1 ms communication step.

ecos drives the FMU itself: its fixed-step algorithm transfers the values set since the last
step before each `fmi3DoStep` and reads the outputs after it, so the command set before the
step from t to t + 1 ms is held over that step, as FMPy holds it.

Agreement targets. The issue's: the step's overshoot within 1 % and the profile's max tracking
error within 2 % of `ema simulate --json`'s figures. Tighter, because the engine runs the same
TR-BDF2 inside `fmi3DoStep` at the tolerances of the CLI run (rtol 1e-7, atol 1e-10, set as
the FMU's `solver.*` parameters, since ecos gives `fmi3EnterInitializationMode` no tolerance):
the traces on the 1 ms grid against the CLI's trace of the same command, which differ only by
TR-BDF2 stopping at every communication point (a few local errors of ~1e-10 m on the rod's
~1 mm: bounded by 1e-9 m, as the FMPy suite bounds its Co-Simulation runs).

The FMUs come from EMA_ECOS_FMU_DIRS (directories separated by `:`, each holding `ema.fmu` and
`redundant_pair.fmu` of one FMI version; .ci/ecos writes them); every test runs on each.
"""

import inspect
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

# The FMPy suite's helpers: the `ema` binary, its runs, the profile and the metrics of spec §6.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python"))
from conftest import (  # noqa: E402,F401
    ema_binary, ema_profile, held_profile_csv, model_path, profile_signal, run_ema,
)
from metrics import (  # noqa: E402
    STEP_AMPLITUDE, profile_metrics, relative_difference, step_metrics,
)

INTERVAL = 1e-3  # the communication step, s
STEP_TIME = 0.1  # the 1 mm step's instant, s (the CLI's `step` scenario)
INSTANCE = "ema"
TOLERANCES = {"solver.relative_tolerance": 1e-7, "solver.absolute_tolerance": 1e-10}
TRACE_BOUND_M = 1e-9
# The CLI's held profile moves each change of the command this much earlier (a ramp instead of
# a jump, since a profile file needs strictly increasing times).
HELD_RAMP_S = inspect.signature(held_profile_csv).parameters["ramp"].default
# The agreement targets against `ema simulate --json`.
STEP_OVERSHOOT_TARGET = 1e-2
PROFILE_MAX_ERROR_TARGET = 2e-2


def fmu_directories():
    listed = os.environ.get("EMA_ECOS_FMU_DIRS")
    if not listed:
        raise RuntimeError("EMA_ECOS_FMU_DIRS is not set: run .ci/ecos (it writes the FMUs)")
    return [Path(d) for d in listed.split(":") if d]


@pytest.fixture(params=fmu_directories(), ids=lambda d: d.name)
def fmus(request):
    directory = request.param
    found = {name: directory / f"{name}.fmu" for name in ["ema", "redundant_pair"]}
    for path in found.values():
        if not path.is_file():
            pytest.fail(f"{path} is missing: run .ci/ecos (it writes it)")
    return found


def run_in_ecos(fmu, commands, outputs):
    """Co-Simulation of `fmu` in ecos at the 1 ms step: `commands[k]` is set as
    `position_command` before the step from k ms; returns the time and each output at every
    communication point, the start included."""
    EcosLib.set_log_level("warn")
    with EcosSimulationStructure() as structure:
        structure.add_model(INSTANCE, str(fmu))
        with EcosSimulation(structure=structure, step_size=INTERVAL) as sim:
            for name, value in TOLERANCES.items():
                sim.set_real(f"{INSTANCE}::{name}", value)
            sim.init()
            for name, value in TOLERANCES.items():
                assert sim.get_real(f"{INSTANCE}::{name}") == value, name
            samples = np.empty((len(commands) + 1, len(outputs)))
            times = np.empty(len(commands) + 1)
            identifiers = [f"{INSTANCE}::{name}" for name in outputs]

            def record(k):
                times[k] = sim.get_time()
                samples[k] = [sim.get_real(identifier) for identifier in identifiers]

            record(0)
            for k, command in enumerate(commands):
                sim.set_real(f"{INSTANCE}::position_command", float(command))
                sim.step()
                record(k + 1)
            sim.terminate()
    # ecos adds the step to its clock each time: the grid up to rounding.
    assert np.allclose(times, np.arange(len(times)) * INTERVAL, rtol=0.0, atol=1e-9)
    return np.arange(len(times)) * INTERVAL, {n: samples[:, i] for i, n in enumerate(outputs)}


def step_commands(stop_time):
    starts = np.arange(round(stop_time / INTERVAL)) * INTERVAL
    return np.where(starts >= STEP_TIME - INTERVAL / 2, STEP_AMPLITUDE, 0.0)


def largest_difference(time, trace, grid, name):
    assert len(grid) == len(time), (len(grid), len(time))
    assert np.allclose(grid["time"], time, rtol=0.0, atol=1e-9)
    return float(np.max(np.abs(trace[name] - grid[name])))


def test_step_matches_ema_simulate(fmus, ema_binary, tmp_path):
    outputs = ["surface_position", "rod_position"]
    time, trace = run_in_ecos(fmus["ema"], step_commands(2.0), outputs)
    host = step_metrics(time, trace["surface_position"])
    summary, grid = run_ema(ema_binary, tmp_path, "step")
    on_grid = step_metrics(grid["time"], grid["surface_position"])
    differences = {n: largest_difference(time, trace, grid, n) for n in outputs}
    overshoot = relative_difference(host["overshoot_percent"], summary["overshoot_percent"])
    print(f"\n{fmus['ema']}: step, overshoot % ecos {host['overshoot_percent']:.9f}, "
          f"ema --json {summary['overshoot_percent']:.9f} (relative difference {overshoot:.2e}), "
          f"ema grid {on_grid['overshoot_percent']:.9f}; residual p2p m ecos "
          f"{host['residual_p2p_m']:.9e}, ema --json {summary['residual_p2p_m']:.9e}"
          f"\n  largest |ecos - ema simulate| on the 1 ms grid {differences} m")
    assert host["overshoot_percent"] > 1.0  # the surface follows the step and overshoots
    assert overshoot < STEP_OVERSHOOT_TARGET
    for name, difference in differences.items():
        assert difference < TRACE_BOUND_M, name


def test_profile_matches_ema_simulate(fmus, ema_profile, profile_signal):
    command_time = profile_signal["time"]
    command = profile_signal["position_command"]
    stop_time = float(command_time[-1])
    # The value at each step's start, which the CLI's held run (`ema_profile["held"]`) takes.
    starts = np.arange(round(stop_time / INTERVAL)) * INTERVAL
    outputs = ["rod_position", "motor_current"]
    time, trace = run_in_ecos(fmus["ema"], np.interp(starts, command_time, command), outputs)

    def metrics(run):
        return profile_metrics(run["time"], run["rod_position"], run["motor_current"],
                               command_time, command)

    host = metrics({"time": time, **trace})
    summary, linear_grid = ema_profile["linear"]
    _, held_grid = ema_profile["held"]
    linear, held = metrics(linear_grid), metrics(held_grid)
    max_error = relative_difference(host["max_error_m"], summary["max_error_m"])
    differences = {n: largest_difference(time, trace, held_grid, n) for n in ["rod_position"]}
    # The CLI's command leads the held one by up to HELD_RAMP_S, so its rod leads by as much:
    # at most that times the rod's speed on top of the integration error.
    rod_speed = float(np.max(np.abs(np.diff(held_grid["rod_position"]) / INTERVAL)))
    bound = TRACE_BOUND_M + HELD_RAMP_S * rod_speed
    print(f"\n{fmus['ema']}: profile, max error m ecos {host['max_error_m']:.9e}, "
          f"ema --json {summary['max_error_m']:.9e} (relative difference {max_error:.2e}), "
          f"ema on the held command {held['max_error_m']:.9e}; peak current A ecos "
          f"{host['peak_current_a']:.7f}, ema --json {summary['peak_current_a']:.7f}, "
          f"held {held['peak_current_a']:.7f}"
          f"\n  largest |ecos - ema simulate, held command| on the 1 ms grid {differences} m "
          f"(bound {bound:.3e} m: {TRACE_BOUND_M:.0e} m + {HELD_RAMP_S:.0e} s x the rod's "
          f"{rod_speed:.4e} m/s)")
    assert host["max_error_m"] > 1e-4  # the rod lags the ramps
    assert max_error < PROFILE_MAX_ERROR_TARGET
    # The CLI's linear command, on its grid, is what --json's max error sees.
    assert relative_difference(linear["max_error_m"], summary["max_error_m"]) < 1e-9
    for name, difference in differences.items():
        assert difference < bound, name


def test_model_fmu_step_matches_ema_simulate(fmus, ema_binary, tmp_path):
    outputs = ["left.rod_position", "right.rod_position", "surface_position"]
    time, trace = run_in_ecos(fmus["redundant_pair"], step_commands(2.0), outputs)
    summary, grid = run_ema(ema_binary, tmp_path, "step", "--model",
                            model_path("redundant_pair.toml"))
    rod = step_metrics(time, trace["left.rod_position"])
    rod_cli = step_metrics(grid["time"], grid["left.rod_position"])
    surface = step_metrics(time, trace["surface_position"])
    surface_cli = summary["chains"]["left"]["overshoot_percent"]
    differences = {n: largest_difference(time, trace, grid, n) for n in outputs}
    print(f"\n{fmus['redundant_pair']}: step, left.rod_position overshoot % ecos "
          f"{rod['overshoot_percent']:.9f}, ema grid {rod_cli['overshoot_percent']:.9f}; "
          f"surface overshoot % ecos {surface['overshoot_percent']:.9f}, ema --json (left) "
          f"{surface_cli:.9f}\n  largest |ecos - ema simulate --model| on the 1 ms grid "
          f"{differences} m")
    assert rod["overshoot_percent"] > 1.0
    assert relative_difference(rod["overshoot_percent"], rod_cli["overshoot_percent"]) < (
        STEP_OVERSHOOT_TARGET)
    assert relative_difference(surface["overshoot_percent"], surface_cli) < STEP_OVERSHOOT_TARGET
    for name, difference in differences.items():
        assert difference < TRACE_BOUND_M, name
