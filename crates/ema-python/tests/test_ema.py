"""The Python package against the CLI, its errors, the Monte Carlo on Dask, the GIL."""

import json
import math
import os
import pickle
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import ema

ROOT = Path(__file__).resolve().parents[3]
EMA_BIN = os.environ.get("EMA_BIN", str(ROOT / "target" / "debug" / "ema"))

# Three parameters of the manufacturing tolerances: enough to move both metrics.
TOLERANCES = {
    "prsm.clearance": {"distribution": "uniform", "lower": 0.0, "upper": 2e-5},
    "prsm.contact_stiffness": {"distribution": "normal", "relative_sigma": 0.1},
    "structure.transmission_stiffness": {
        "distribution": "normal",
        "relative_sigma": 0.1,
        "truncate": (1e6, 1e9),
    },
}


def cli(*args):
    """The CLI's JSON output for ``args``."""
    out = subprocess.run(
        [EMA_BIN, *args, "--json"], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout)


SOLVER_FIELDS = ("steps", "rejected_steps", "rhs_evaluations", "wall_time_s")


@pytest.mark.parametrize("scenario", ["step", "profile"])
def test_simulate_equals_the_cli(scenario):
    p = ema.Parameters()
    p["prsm.clearance"] = 1e-5
    expected = cli("simulate", "--scenario", scenario, "--set", "prsm.clearance=1e-5")
    run = ema.simulate(p, scenario, trace=False)
    for name, value in run.metrics.items():
        assert value == expected[name], name
        assert getattr(run, name) == value
    assert run.statistics["steps"] == expected["steps"]
    assert run.statistics["rhs_evaluations"] == expected["rhs_evaluations"]


def test_the_time_series_are_the_run_on_its_grid():
    run = ema.simulate(ema.Parameters(), "step")
    # 2 s on the 0.1 ms grid, both ends included.
    assert run.time.shape == (20001,)
    assert run.time[0] == 0.0 and math.isclose(run.time[-1], 2.0)
    assert np.allclose(np.diff(run.time), 1e-4)
    # The command is the 1 mm step at 0.1 s; the surface settles near it.
    command = run["position_command"]
    assert command[run.time < 0.1].max() == 0.0
    assert np.all(command[run.time > 0.1] == 1e-3)
    surface = run["surface_position"]
    assert surface.dtype == np.float64 and surface.shape == run.time.shape
    # The overshoot metric is the maximum over the grid and every accepted step (model-spec,
    # metric definitions), as a percentage of the step: at least the series' maximum, and
    # above it by no more than the peak's curvature allows between two grid points,
    # ½·|ẍ|·(Δt/2)² (10 % for the curvature's change over the interval).
    peak = int(surface.argmax())
    dt = 1e-4
    curvature = abs(surface[peak + 1] - 2.0 * surface[peak] + surface[peak - 1]) / dt**2
    shortfall = 0.5 * curvature * (dt / 2.0) ** 2 / 1e-3 * 100.0
    overshoot = (surface.max() - 1e-3) / 1e-3 * 100.0
    assert overshoot <= run.overshoot_percent + 1e-12
    assert run.overshoot_percent - overshoot <= 1.1 * shortfall + 1e-12
    assert "motor_current" in run.names and "voltage" in run.names
    with pytest.raises(KeyError, match="no series `nope`"):
        run["nope"]


def test_modes_equal_the_cli():
    expected = cli("modes")
    result = ema.modes(ema.Parameters())
    for group in ("structural", "closed_loop"):
        assert len(result[group]) == len(expected[group])
        for mine, theirs in zip(result[group], expected[group]):
            for field in ("freq_hz", "damping_ratio", "damped_freq_hz"):
                assert mine[field] == theirs[field]
            assert mine["participation"] == theirs["participation"]
    assert result["series_formula_hz"] == expected["series_formula_hz"]
    assert result["real_poles"] == expected["real_poles"]


def test_bode_equals_the_cli():
    frequencies = [0.5, 2.0, 8.0, 30.0]
    expected = cli(
        "bode", "--input", "position_command", "--output", "rod_position",
        "--frequencies", ",".join(map(str, frequencies)),
        "--f-min", "0.5", "--f-max", "30",
    )
    result = ema.bode(ema.Parameters(), "position_command", "rod_position", frequencies)
    for field in ("freq_hz", "magnitude", "magnitude_db", "phase_deg"):
        assert isinstance(result[field], np.ndarray)
        assert result[field].tolist() == [p[field] for p in expected["points"]], field
    assert result["bandwidth_hz"] == expected["bandwidth_hz"]


def test_margins_equal_the_cli():
    assert ema.margins(ema.Parameters()) == cli("margins")


def test_margins_of_an_unstable_loop_are_refused_as_the_cli_refuses_them():
    p = ema.Parameters()
    p["controller.position_sensor"] = "lvdt"
    with pytest.raises(ema.EmaError) as refused:
        ema.margins(p)
    out = subprocess.run(
        [EMA_BIN, "margins", "--set", "controller.position_sensor=lvdt"],
        capture_output=True, text=True,
    )
    assert out.returncode == 1
    message = str(refused.value)
    assert "unstable" in message and "Re λ > 0" in message
    assert message in out.stderr


def test_parameters_by_dotted_key_and_toml_round_trip():
    p = ema.Parameters()
    p["prsm.clearance"] = 5e-5
    assert p["prsm.clearance"] == 5e-5
    assert p != ema.Parameters()
    q = ema.Parameters.from_toml(p.to_toml())
    assert q == p
    assert pickle.loads(pickle.dumps(p)) == p
    assert "prsm.clearance" in p and "prsm.nope" not in p
    assert set(p.to_dict()) == set(ema.Parameters.keys())


def test_errors_arrive_as_exceptions_with_the_rust_message():
    p = ema.Parameters()
    with pytest.raises(ema.EmaError, match=r"structure.nut_mass.*out of range"):
        p["structure.nut_mass"] = -1.0
    assert p == ema.Parameters(), "a refused setting leaves the set unchanged"
    with pytest.raises(ema.EmaError, match=r"unknown parameter `prsm.clearence`.*prsm.clearance"):
        p["prsm.clearence"] = 1e-5
    with pytest.raises(ema.EmaError, match=r"unknown parameter"):
        p["prsm.clearence"]
    with pytest.raises(ema.EmaError, match=r"scenario.*step \| profile"):
        ema.simulate(p, "ramp")
    with pytest.raises(ema.EmaError, match=r"method"):
        ema.simulate(p, "step", method="euler")
    with pytest.raises(ValueError, match=r"tolerance of prsm.clearance: sigma"):
        ema.monte_carlo({"prsm.clearance": {"distribution": "normal", "sigma": -1.0}}, 2)
    # The CLI's message is the same text.
    out = subprocess.run(
        [EMA_BIN, "params", "--set", "structure.nut_mass=-1"], capture_output=True, text=True
    )
    with pytest.raises(ema.EmaError) as raised:
        ema.Parameters()["structure.nut_mass"] = -1.0
    assert str(raised.value) in out.stderr


def test_a_custom_command_profile():
    times = [0.0, 0.5, 1.0]
    positions = [0.0, 1e-3, 1e-3]
    run = ema.simulate(ema.Parameters(), "profile", command=(times, positions))
    assert math.isclose(run.time[-1], 1.0)
    assert np.allclose(run["position_command"][run.time >= 0.5], 1e-3)
    with pytest.raises(ema.EmaError, match="only with scenario"):
        ema.simulate(ema.Parameters(), "step", command=(times, positions))


def test_sweep_mirrors_the_cli():
    rows = ema.sweep(ema.Parameters(), "prsm.clearance", [2e-6, 5e-5], "step")
    expected = cli("sweep", "--param", "prsm.clearance", "--values", "2e-6,5e-5",
                   "--scenario", "step", "--quiet")["rows"]
    # One row per value on both sides: `zip` alone would stop at the shorter.
    assert len(rows) == len(expected) == 2
    for mine, theirs in zip(rows, expected):
        assert mine["overshoot_percent"] == theirs["overshoot_percent"]
        assert mine["prsm.clearance"] == theirs["value"]
    # The article's trend: a larger clearance overshoots more.
    assert rows[1]["overshoot_percent"] > rows[0]["overshoot_percent"]


def test_monte_carlo_on_a_local_cluster_equals_the_local_run_bit_for_bit():
    distributed = pytest.importorskip("distributed")
    local = ema.monte_carlo(TOLERANCES, 64, "step", seed=11, threads=2)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        remote = ema.monte_carlo(TOLERANCES, 64, "step", seed=11, client=client, batch_size=5)
    assert np.array_equal(local.index, np.arange(64))
    assert np.array_equal(remote.index, local.index)
    for key in TOLERANCES:
        assert local.parameters[key].tobytes() == remote.parameters[key].tobytes()
    for name in local.metric_names:
        assert local.metrics[name].tobytes() == remote.metrics[name].tobytes(), name
    assert remote.errors == local.errors
    # The draws follow their distributions' supports.
    assert np.all((local.parameters["prsm.clearance"] >= 0.0)
                  & (local.parameters["prsm.clearance"] < 2e-5))
    damping = local.surface_mode_damping
    assert np.all((damping > 0.0) & (damping < 1.0))


def test_a_monte_carlo_sample_is_the_simulation_of_its_drawn_parameters():
    result = ema.monte_carlo(TOLERANCES, 3, "step", seed=5)
    record = result.to_records()[2]
    p = ema.Parameters()
    for key in TOLERANCES:
        p[key] = record[key]
    run = ema.simulate(p, "step", trace=False)
    assert record["overshoot_percent"] == run.overshoot_percent
    closed = ema.modes(p)["closed_loop"]
    surface = max(closed, key=lambda m: m["participation"]["surface"])
    assert record["surface_mode_damping"] == surface["damping_ratio"]


def test_failed_samples_carry_their_message():
    tolerances = {"structure.nut_mass": {"distribution": "normal", "mean": 0.0, "sigma": 1.0}}
    result = ema.monte_carlo(tolerances, 8, "step", seed=1)
    masses = result.parameters["structure.nut_mass"]
    assert len(masses) == len(result.errors) == len(result.overshoot_percent) == 8
    for mass, error, overshoot in zip(masses, result.errors, result.overshoot_percent):
        if mass <= 0.0:
            assert "structure.nut_mass" in error and math.isnan(overshoot)
        else:
            assert error is None and overshoot > 0.0
    assert len(result.failed) == int(np.sum(masses <= 0.0)) > 0


def test_the_gil_is_released_while_a_profile_runs():
    ticks = 0
    running = threading.Event()
    done = threading.Event()

    def count():
        nonlocal ticks
        running.set()
        while not done.is_set():
            ticks += 1
            time.sleep(0)

    counter = threading.Thread(target=count)
    counter.start()
    running.wait()
    before = ticks
    started = time.perf_counter()
    # Profiles one after another for at least half a second whatever the machine's speed; a
    # run that held the interpreter would let the counter in only between runs.
    runs = 0
    while time.perf_counter() - started < 0.5:
        ema.simulate(ema.Parameters(), "profile", method="adaptive", trace=False)
        runs += 1
    elapsed = time.perf_counter() - started
    during = ticks - before
    # The counter's own pace over as long a wait with the interpreter free (the main thread
    # asleep), on the machine as loaded as it is now.
    before = ticks
    time.sleep(elapsed)
    free = ticks - before
    done.set()
    counter.join()
    # With the interpreter held for each run the counter could advance only between runs
    # (some ticks per run); released, it counts at about its free pace (a run takes one core).
    assert free > 100, f"the counter itself made {free} ticks in {elapsed:.2f} s"
    assert during > free / 10, f"{during} ticks during {runs} runs, {free} free, in {elapsed:.2f} s"
    assert during > 100 * runs, f"{during} ticks during {runs} runs"
