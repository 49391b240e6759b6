"""Fixtures: the FMUs (FMI 3.0 and 2.0) and the `ema` binary, built by .ci/fmi (paths from the
environment), and what a host needs to drive either version the same way."""

import json
import os
import subprocess
from ctypes import byref
from pathlib import Path

import fmpy
import fmpy.fmi2
import fmpy.fmi3
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[4]


# The FMU's inputs as an FMPy signal, every one given (the rate and the force as zero) so that
# FMPy sets each.
INPUTS = [("time", np.float64), ("position_command", np.float64),
          ("command_rate", np.float64), ("external_force", np.float64)]
# The 1 mm step at 0.1 s, held to 2 s.
STEP_INPUT = np.array(
    [(0.0, 0.0, 0.0, 0.0), (0.1, 0.0, 0.0, 0.0), (0.1, 1e-3, 0.0, 0.0), (2.0, 1e-3, 0.0, 0.0)],
    dtype=INPUTS,
)


def _path(variable, default):
    return Path(os.environ.get(variable, ROOT / default))


@pytest.fixture(scope="session")
def ema_binary():
    path = _path("EMA_BIN", "target/debug/ema")
    if not path.is_file():
        pytest.fail(f"{path} is missing: run .ci/fmi (it builds it)")
    return path


def _fmu(variable, default):
    path = _path(variable, default)
    if not path.is_file():
        pytest.fail(f"{path} is missing: run .ci/fmi (it builds it)")
    return str(path)


@pytest.fixture(scope="session")
def fmu_path():
    return _fmu("EMA_FMU", "target/fmi/ema.fmu")


@pytest.fixture(scope="session")
def fmu2_path():
    return _fmu("EMA_FMU2", "target/fmi/ema-fmi2.fmu")


# The FMI versions `ema fmu --fmi-version` writes, with the options that write each.
VERSIONS = {"3.0": [], "2.0": ["--fmi-version", "2"]}


@pytest.fixture(scope="session", params=list(VERSIONS), ids=["fmi3", "fmi2"])
def versioned_fmu(request, fmu_path, fmu2_path):
    """The reference's FMU in each FMI version, one test each."""
    return {"3.0": fmu_path, "2.0": fmu2_path}[request.param]


def collecting_logger():
    """A host logger for either version (FMI 2.0's callback also passes the instance name;
    FMPy's logger proxy formats its message): the (status, message) list it fills, and it."""
    messages = []

    def logger(*args):
        status, _category, message = args[-3:]
        messages.append((status, message.decode()))

    return messages, logger


def co_simulation_slave(fmu_path, logger, unzipped=None):
    """The FMU's Co-Simulation slave of its own FMI version, instantiated with `logger` (from
    `unzipped`, the extracted FMU, if given), with get and set functions for reals that are
    named the same in both versions: (model description, slave, get_real, set_real)."""
    md = fmpy.read_model_description(fmu_path)
    unzipped = unzipped or fmpy.extract(fmu_path)
    if md.fmiVersion == "2.0":
        slave = fmpy.fmi2.FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                                    modelIdentifier=md.coSimulation.modelIdentifier)
        callbacks = fmpy.fmi2.fmi2CallbackFunctions()
        callbacks.logger = fmpy.fmi2.fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmpy.fmi2.fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        callbacks.freeMemory = fmpy.fmi2.fmi2CallbackFreeMemoryTYPE(fmpy.free)
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(byref(callbacks))
        slave.instantiate(callbacks=callbacks)
        slave.setupExperiment(startTime=0.0)
        return md, slave, slave.getReal, slave.setReal
    slave = fmpy.fmi3.FMU3Slave(guid=md.guid, unzipDirectory=unzipped,
                                modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate(logMessage=logger)
    return md, slave, slave.getFloat64, slave.setFloat64


@pytest.fixture(scope="session")
def library_path():
    return _path("EMA_FMI_LIBRARY", "target/fmi/libema_fmi.so")


def model_path(name):
    """A model file of the repository's models/."""
    return str(ROOT / "models" / name)


def write_model_fmu(ema_binary, library_path, model, out, *extra):
    """`ema fmu --model models/MODEL` (with `extra` options, e.g. `--set KEY=VALUE`) to `out`."""
    subprocess.run(
        [str(ema_binary), "fmu", "--model", model_path(model), "--out", str(out),
         "--library", str(library_path), *extra],
        check=True, capture_output=True, text=True,
    )
    return str(out)


@pytest.fixture(scope="session")
def profile_signal():
    """The 40 s command profile as an FMPy input signal (time in s, command in m)."""
    table = np.genfromtxt(
        ROOT / "crates/ema-system/data/command-profile.csv", delimiter=",", skip_header=1
    )
    signal = np.zeros(len(table), dtype=INPUTS)
    signal["time"] = table[:, 0]
    signal["position_command"] = table[:, 1] * 1e-3
    return signal


def run_ema(ema_binary, tmp_path, scenario, *extra):
    """`ema simulate --json --out CSV` at tight TR-BDF2 tolerances: its JSON metrics and the
    samples of its 1 ms grid as a structured array."""
    csv = tmp_path / f"{scenario}.csv"
    result = subprocess.run(
        [str(ema_binary), "simulate", "--scenario", scenario, "--json", "--out", str(csv),
         "--method", "trbdf2", "--rtol", "1e-7", "--atol", "1e-10", *extra],
        check=True, capture_output=True, text=True,
    )
    # `deletechars=""`: a model's columns keep their dots (`left.rod_position`).
    rows = np.genfromtxt(csv, delimiter=",", names=True, deletechars="")
    # The trace also holds the end of every accepted step: keep the 1 ms grid.
    on_grid = np.abs(rows["time"] * 1e3 - np.round(rows["time"] * 1e3)) < 1e-6
    return json.loads(result.stdout), rows[on_grid]


def held_profile_csv(profile_signal, path, interval=1e-3, ramp=1e-6):
    """The profile as a host holding it over each communication step sees it: the value at
    each step's start, held, with a `ramp` s ramp to the next (a profile file needs strictly
    increasing times). For `ema simulate --profile`: time in s, command in mm."""
    end = profile_signal["time"][-1]
    starts = np.arange(0.0, end + interval / 2, interval)
    values = np.interp(starts, profile_signal["time"], profile_signal["position_command"])
    with open(path, "w") as out:
        out.write("time_s,rod_position_command_mm\n")
        for k, (t, x) in enumerate(zip(starts, values)):
            out.write(f"{t:.9f},{x * 1e3:.12g}\n")
            if k + 1 < len(starts):
                out.write(f"{starts[k + 1] - ramp:.9f},{x * 1e3:.12g}\n")
    return path


@pytest.fixture(scope="session")
def ema_profile(ema_binary, profile_signal, tmp_path_factory):
    """`ema simulate --scenario profile` on the built-in profile (linear interpolation), and
    on that profile held over 1 ms steps as FMPy gives it to the FMU: (JSON, grid) each."""
    directory = tmp_path_factory.mktemp("ema-profile")
    linear = run_ema(ema_binary, directory, "profile")
    held_file = held_profile_csv(profile_signal, directory / "held-profile.csv")
    held_directory = directory / "held"
    held_directory.mkdir()
    held = run_ema(ema_binary, held_directory, "profile", "--profile", str(held_file))
    return {"linear": linear, "held": held}
