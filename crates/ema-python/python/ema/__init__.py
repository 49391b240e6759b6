"""Dynamics of aircraft electro-mechanical actuators with a planetary roller screw.

The ``ema`` Rust workspace from Python: models read from a model file or built part by part
(``ema.Model``, ``ema.ModelBuilder``), parameters by dotted key, the ``step`` and ``profile``
scenarios with their time series as numpy arrays, the linear analyses (modes, Bode, margins),
sweeps, the tolerance Monte Carlo, locally on all cores or on a Dask cluster, and the
calibration to a measured trace (``fit``). Every analysis takes a model, or a parameter set
for the reference on it. Every computation runs in Rust with the interpreter released.

>>> import ema
>>> p = ema.Parameters()
>>> p["prsm.clearance"] = 5e-5
>>> run = ema.simulate(p, "step")
>>> run.overshoot_percent > 0
True
>>> pair = ema.Model.from_toml('''
... [[part]]
... name = "surface"
... type = "mass"
... mass = "structure.surface_mass"
... [[part]]
... name = "left"
... type = "drive_chain"
... surface = "surface"
... [[part]]
... name = "right"
... type = "drive_chain"
... surface = "surface"
... ''')
>>> sorted(ema.simulate(pair, "step", trace=False).chains)
['left', 'right']
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Union

import numpy as np

from ._ema import (
    Chain,
    DriveChain,
    EmaError,
    Model,
    ModelBuilder,
    Node,
    Parameters,
    _fit,
    _monte_carlo_batch,
    _simulate,
    bode,
    margins,
    modes,
    read_tolerances,
    sweep,
)

__all__ = [
    "Chain",
    "DriveChain",
    "EmaError",
    "Model",
    "ModelBuilder",
    "MonteCarloResult",
    "Node",
    "Parameters",
    "SimulationResult",
    "bode",
    "fit",
    "key",
    "load_tolerances",
    "margins",
    "modes",
    "monte_carlo",
    "simulate",
    "sweep",
]


Subject = Union[Parameters, Model]
"""What every analysis takes: a model, or a parameter set for the reference on it."""


def key(name: str, scale: float = 1.0, set: Optional[str] = None) -> Dict[str, Any]:
    """A part's value read from a parameter set, as the model file writes it
    (``{ key = "structure.aero_stiffness", scale = 0.5 }``): ``scale`` times the number
    ``name`` of the set ``set`` (default: the shared set)."""
    value: Dict[str, Any] = {"key": name, "scale": scale}
    if set is not None:
        value["set"] = set
    return value


class SimulationResult:
    """One scenario run: its metrics and, unless ``trace=False``, its time series.

    ``result.metrics`` is a dict (``max_error_m``, ``overshoot_percent``, ...; None where a
    metric is undefined), each also an attribute (``result.max_error_m``): the first drive
    chain's. ``result.chains`` holds every chain's, by the chain's name (``"left"``; ``""``
    for a chain at the top level, as the reference's). ``result.statistics`` says what the
    solver did. ``result.time`` and ``result[name]`` are numpy arrays on the metric grid
    (0.1 ms for ``step``, 1 ms for ``profile``), one per state, input and signal of the model
    under the model's names (``result.names``: ``left.rod_position``), SI units.

    ``result.mission`` is None for a plain run; for a mission run (faults, repeats,
    ``mission=True``) it is the mission's report, every figure ``ema simulate --fault ...
    --json`` prints under the same names and more: ``scenario`` (the first chain's metrics),
    ``faults`` (the largest peaks over the chains, the earliest detection), ``thermal``,
    ``energy`` (with every term's and part's), and ``chains`` (a list: each chain's
    ``metrics``, ``faults``, ``thermal`` and currents under its ``chain`` name).
    """

    def __init__(
        self,
        scenario: str,
        metrics: Dict[str, Optional[float]],
        statistics: Dict[str, float],
        time: np.ndarray,
        series: Dict[str, np.ndarray],
        chains: Optional[Dict[str, Dict[str, Optional[float]]]] = None,
        mission: Optional[Dict[str, Any]] = None,
    ) -> None:
        self.scenario = scenario
        self.metrics = metrics
        self.statistics = statistics
        self.time = time
        self.series = series
        self.chains = chains if chains is not None else {"": metrics}
        self.mission = mission

    @property
    def names(self) -> List[str]:
        """The series' names: every state, then every input, then every signal."""
        return list(self.series)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self.series[name]
        except KeyError:
            raise KeyError(
                f"no series `{name}`; the series are: time, {', '.join(self.series)}"
            ) from None

    def __getattr__(self, name: str) -> Any:
        metrics = self.__dict__.get("metrics", {})
        if name in metrics:
            return metrics[name]
        raise AttributeError(f"SimulationResult has no metric or attribute `{name}`")

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={v!r}" for k, v in self.metrics.items())
        return f"SimulationResult({self.scenario!r}, {shown})"


def simulate(
    params: Optional[Subject] = None,
    scenario: str = "step",
    command: Any = None,
    method: Optional[str] = None,
    *,
    rtol: Optional[float] = None,
    atol: Optional[float] = None,
    fixed_step: float = 1e-4,
    trace: bool = True,
    faults: Optional[Sequence[str]] = None,
    repeat: Optional[int] = None,
    detection_threshold: Optional[float] = None,
    drive_efficiency: Optional[float] = None,
    mission: bool = False,
) -> SimulationResult:
    """Runs ``scenario`` (``"step"`` or ``"profile"``) on ``params``: an ``ema.Model``, or
    ``ema.Parameters`` for the reference on them (default: the spec's reference).

    ``command`` replaces the built-in profile: a path to a CSV (time in s, command in mm, as
    ``ema simulate --profile``) or a pair ``(times_s, positions_m)``. ``method`` is the CLI's
    ``--method`` (``auto``, ``adaptive``, ``trbdf2``, ``rosenbrock``, ``rk4``, ``ros2``);
    ``rtol``/``atol`` override its tolerances, ``fixed_step`` is the step of ``rk4`` and
    ``ros2`` (s). ``trace=False`` keeps the metrics only.

    A mission run (``ema simulate --fault``): ``faults`` as ``--fault`` takes them,
    ``"[CHAIN.]KIND[=VALUE]@ONSET_S"`` (``"right.jam@0.5"``; without a chain's name the
    fault acts on the only chain), ``repeat`` runs the profile that many times back to back,
    ``detection_threshold`` (m) and ``drive_efficiency`` are ``--detection-threshold`` and
    ``--drive-efficiency``, and ``mission=True`` makes one without faults or repeats
    (``--energy``). A mission run models every winding's heating and audits the energy; its
    report is ``result.mission``.

    Raises ``EmaError`` with the library's message for bad input or a failed run.
    """
    if params is None:
        params = Parameters()
    if command is not None and not isinstance(command, (str, os.PathLike)):
        times, positions = command
        command = (
            np.asarray(times, dtype=float).tolist(),
            np.asarray(positions, dtype=float).tolist(),
        )
    if isinstance(faults, str):
        raise EmaError(
            f"faults: a list of faults such as [{faults!r}], not one text"
        )
    metrics, statistics, time, series, chains, report = _simulate(
        params,
        scenario,
        command,
        method,
        rtol,
        atol,
        fixed_step,
        trace,
        list(faults or ()),
        repeat,
        detection_threshold,
        drive_efficiency,
        mission,
    )
    return SimulationResult(
        scenario,
        metrics,
        statistics,
        time,
        series,
        chains,
        json.loads(report) if report is not None else None,
    )


def load_tolerances(path: Union[str, "os.PathLike[str]"]) -> Dict[str, Dict[str, Any]]:
    """The tolerances of a TOML file (the format of ``ema montecarlo --tolerances``)."""
    with open(path, encoding="utf-8") as file:
        return read_tolerances(file.read())


class MonteCarloResult:
    """The samples of a Monte Carlo study, in index order.

    ``index`` (int64 array); ``parameters``: ``{dotted key: drawn values}``; ``metrics``:
    ``{name: values}`` with NaN for a failed sample or an undefined metric (each metric is also
    an attribute); ``errors``: per sample, None or the error's message. ``to_records()``
    gives one dict per sample, for ``pandas.DataFrame``.
    """

    def __init__(self, batch: Mapping[str, Any]) -> None:
        self.index: np.ndarray = batch["index"]
        self.keys: List[str] = list(batch["keys"])
        self.parameters: Dict[str, np.ndarray] = dict(batch["values"])
        self.metric_names: List[str] = list(batch["metric_names"])
        self.metrics: Dict[str, np.ndarray] = dict(batch["metrics"])
        self.errors: List[Optional[str]] = list(batch["errors"])

    @classmethod
    def concatenate(cls, batches: Sequence[Mapping[str, Any]]) -> "MonteCarloResult":
        """The samples of several batches, in the order given."""
        first = batches[0]
        return cls(
            {
                "index": np.concatenate([b["index"] for b in batches]),
                "keys": first["keys"],
                "values": {
                    k: np.concatenate([b["values"][k] for b in batches])
                    for k in first["keys"]
                },
                "metric_names": first["metric_names"],
                "metrics": {
                    m: np.concatenate([b["metrics"][m] for b in batches])
                    for m in first["metric_names"]
                },
                "errors": [e for b in batches for e in b["errors"]],
            }
        )

    def __len__(self) -> int:
        return len(self.index)

    @property
    def failed(self) -> np.ndarray:
        """The indices of the samples that failed."""
        return self.index[[e is not None for e in self.errors]]

    def __getattr__(self, name: str) -> np.ndarray:
        metrics = self.__dict__.get("metrics", {})
        if name in metrics:
            return metrics[name]
        raise AttributeError(f"MonteCarloResult has no metric or attribute `{name}`")

    def to_records(self) -> List[Dict[str, Any]]:
        """One dict per sample: index, drawn values, metrics, error."""
        records = []
        for row, index in enumerate(self.index):
            record: Dict[str, Any] = {"index": int(index)}
            for key in self.keys:
                record[key] = float(self.parameters[key][row])
            for name in self.metric_names:
                record[name] = float(self.metrics[name][row])
            record["error"] = self.errors[row]
            records.append(record)
        return records

    def __repr__(self) -> str:
        return (
            f"MonteCarloResult({len(self)} samples, {len(self.failed)} failed, "
            f"keys={self.keys})"
        )


def _parameters_from_toml(text: str) -> Parameters:
    """Unpickling of ``Parameters`` (a function of this module, so pickle finds it)."""
    return Parameters.from_toml(text)


def _model_from_state(text: str, path: Optional[str], settings: List[str]) -> Model:
    """Unpickling of ``Model``: its text (read from ``path`` when it came from a file, for
    the parameter files it names), then its settings."""
    model = Model.from_toml(text, path)
    return model.with_settings(settings) if settings else model


def _run_batch(*args: Any) -> Dict[str, Any]:
    """One Dask task: ``_monte_carlo_batch`` under a name pickle finds on the workers."""
    return _monte_carlo_batch(*args)


def _batches(n: int, batch_size: int) -> Iterator[range]:
    for start in range(0, n, batch_size):
        yield range(start, min(start + batch_size, n))


def monte_carlo(
    tolerances: Union[Mapping[str, Mapping[str, Any]], str, "os.PathLike[str]"],
    n: int,
    scenario: str = "profile",
    seed: int = 0,
    client: Any = None,
    *,
    params: Optional[Subject] = None,
    method: Optional[str] = None,
    batch_size: Optional[int] = None,
    threads: Optional[int] = None,
) -> MonteCarloResult:
    """Draws ``n`` samples of ``tolerances`` over ``params`` (an ``ema.Model``, or
    ``ema.Parameters`` for the reference on them) and runs ``scenario`` and the closed-loop
    modes on each; the metrics are the first chain's, the surface mode its surface's.

    ``tolerances`` maps (scoped: ``right.prsm.clearance``) keys to distributions —
    ``{"distribution": "normal", "sigma": ...}`` (or ``relative_sigma``; optional ``mean``,
    default the nominal value, and ``truncate=(lower, upper)``) or
    ``{"distribution": "uniform", "lower": ..., "upper": ...}`` — or is the path of a TOML
    file of them. Sample ``i``'s values depend only on ``(seed, i, key)``.

    Without ``client`` the samples run here on ``threads`` (default: every core). With a
    ``dask.distributed.Client`` they run as tasks of ``batch_size`` samples (default: four
    tasks per worker), one thread each; the result is bit for bit the local one (the wall
    time of the runs aside, which is not reported). Dask is never imported by this package.
    """
    if params is None:
        params = Parameters()
    if isinstance(tolerances, (str, os.PathLike)):
        tolerances = load_tolerances(tolerances)
    tolerances = {str(k): dict(v) for k, v in tolerances.items()}
    if not isinstance(n, int) or n < 1:
        raise EmaError(f"option `n` = {n!r} is out of range: allowed an integer >= 1")
    if client is None:
        batch = _monte_carlo_batch(
            params, tolerances, 0, n, scenario, seed, method, threads
        )
        return MonteCarloResult(batch)
    # Checked here, before any task is sent, so that bad input fails at once.
    _monte_carlo_batch(params, tolerances, 0, 0, scenario, seed, method, 1)
    if batch_size is None:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        batch_size = max(1, math.ceil(n / (4 * workers)))
    futures = [
        client.submit(
            _run_batch,
            params,
            tolerances,
            r.start,
            r.stop,
            scenario,
            seed,
            method,
            1,
            pure=False,
        )
        for r in _batches(n, batch_size)
    ]
    return MonteCarloResult.concatenate(client.gather(futures))


def _trace_columns(trace: Any) -> Dict[str, Any]:
    """The ``path`` or ``columns`` argument of ``_fit`` for a trace given as a path, a
    mapping of arrays or a pandas DataFrame (anything with ``columns`` and ``[name]``)."""
    if isinstance(trace, (str, os.PathLike)):
        return {"path": os.fspath(trace)}
    if isinstance(trace, Mapping):
        items = list(trace.items())
    elif hasattr(trace, "columns") and hasattr(trace, "__getitem__"):
        items = [(name, trace[name]) for name in trace.columns]
    else:
        raise EmaError(
            f"option `trace` = {type(trace).__name__} is out of range: allowed a path to a "
            "CSV, a dict of arrays or a pandas DataFrame"
        )
    return {
        "columns": [
            (str(name), np.asarray(values, dtype=float).ravel().tolist())
            for name, values in items
        ]
    }


def fit(
    trace: Any,
    fit: Union[Sequence[str], Mapping[str, Optional[Sequence[float]]]],
    channels: Optional[Sequence[str]] = None,
    params: Optional[Union[Parameters, Model]] = None,
    *,
    weights: Optional[Mapping[str, float]] = None,
    starts: int = 1,
    seed: int = 0,
    max_iterations: int = 50,
) -> Dict[str, Any]:
    """Estimates the keys ``fit`` of ``params`` — a model, or a parameter set for the
    reference on it (default: the spec's); also the start — from a measured ``trace``, as
    ``ema fit`` does.

    ``trace`` is the path of a CSV as ``ema fit --trace`` reads it, a dict of arrays or a
    pandas DataFrame: ``time_s`` (s, strictly increasing), the inputs under the model's names
    (``position_command`` in m; ``external_force`` in N if present), every other column a
    measured channel named as ``ema simulate --out`` names it, SI units. ``fit`` is a list of
    keys (bounds ``[p/10, 10·p]`` about the start) or a dict ``{key: (low, high)}`` (None
    for the default bounds); ``channels`` restricts the channels, ``weights`` gives a
    channel's ``1/σ²`` (the others are estimated); ``starts`` adds a Latin hypercube of
    starts in the bounds, seeded by ``seed``.

    Returns a dict of the fields ``ema fit --json`` prints — ``estimates`` (per key:
    ``value``, ``std_error``, ``ci95_low``, ``ci95_high``, ``start``, ``bounds``),
    ``correlation`` (``keys``, ``matrix``), ``residual_rms`` and ``weights`` per channel,
    ``converged``, ``stop_reason``, ``iterations``, ``simulations``, ``sensitivity_runs``,
    ``wall_time_s``, ``warnings``, ``evaluation_path``; a number that is not finite (the
    standard error of a key the data do not inform) is None, as it is ``null`` there — with
    ``time``, ``measured`` and ``fitted`` (per channel) as numpy arrays,
    ``parameter_file`` (the fitted parameter sets as TOML, what ``--out-params`` writes) and
    ``params``, the shared parameter set with the estimates in. A fit that does not converge is
    returned with ``converged`` False and why it stopped; bad input raises ``EmaError``.
    """
    if params is None:
        params = Parameters()
    if isinstance(fit, Mapping):
        keys = []
        for key, bounds in fit.items():
            if bounds is None:
                keys.append((str(key), None, None))
            else:
                low, high = bounds
                keys.append((str(key), float(low), float(high)))
    elif isinstance(fit, str):
        keys = [(fit, None, None)]
    else:
        keys = [(str(key), None, None) for key in fit]
    return _fit(
        params,
        keys,
        channels=list(channels or []),
        weights=[(str(k), float(v)) for k, v in (weights or {}).items()],
        starts=starts,
        seed=seed,
        max_iterations=max_iterations,
        **_trace_columns(trace),
    )
