"""Type stubs of the compiled core ``ema._ema`` (re-exported by ``ema``)."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

class EmaError(ValueError):
    """An error of the ema library, with its message (key, value and allowed range)."""

class Parameters:
    """The parameter set of the reference actuator, read and written by dotted key."""

    def __init__(self) -> None: ...
    @staticmethod
    def from_toml(text: str) -> "Parameters": ...
    @staticmethod
    def from_file(path: Union[str, "os.PathLike[str]"]) -> "Parameters": ...
    def to_toml(self) -> str: ...
    @staticmethod
    def keys() -> List[str]: ...
    def to_dict(self) -> Dict[str, Union[float, int, bool, str]]: ...
    def copy(self) -> "Parameters": ...
    def __getitem__(self, key: str) -> Union[float, int, bool, str]: ...
    def __setitem__(self, key: str, value: Union[float, int, bool, str]) -> None: ...
    def __contains__(self, key: str) -> bool: ...
    def __eq__(self, other: object) -> bool: ...

def _simulate(
    params: Parameters,
    scenario: str,
    command: Any = None,
    method: Optional[str] = None,
    rtol: Optional[float] = None,
    atol: Optional[float] = None,
    fixed_step: float = 1e-4,
    trace: bool = True,
) -> Tuple[
    Dict[str, Optional[float]],
    Dict[str, float],
    npt.NDArray[np.float64],
    Dict[str, npt.NDArray[np.float64]],
]: ...
def modes(
    params: Parameters,
    keep_clearance: bool = False,
    keep_gear_losses: bool = False,
    keep_friction: bool = False,
    keep_inert_states: bool = False,
) -> Dict[str, Any]:
    """``structural`` and ``closed_loop``: lists of mode records (``freq_hz``,
    ``damping_ratio``, ``damped_freq_hz``, ``participation``); ``real_poles``,
    ``series_formula_hz``, ``structural_stable``, ``closed_loop_stable``."""

def bode(
    params: Parameters,
    input: str,
    output: str,
    frequencies: Sequence[float],
    bandwidth_range: Optional[Tuple[float, float]] = None,
    keep_clearance: bool = False,
    keep_gear_losses: bool = False,
    keep_friction: bool = False,
    keep_inert_states: bool = False,
) -> Dict[str, Any]:
    """``freq_hz``, ``magnitude``, ``magnitude_db``, ``phase_deg`` (arrays), ``input``,
    ``output``, ``bandwidth_hz``."""

def margins(
    params: Parameters,
    keep_clearance: bool = False,
    keep_gear_losses: bool = False,
    keep_friction: bool = False,
    keep_inert_states: bool = False,
) -> Dict[str, Optional[float]]:
    """``gain_margin_db``, ``phase_margin_deg``, ``crossover_hz``, ``phase_crossover_hz``."""

def sweep(
    params: Parameters,
    key: str,
    values: Sequence[float],
    scenario: str,
    key2: Optional[str] = None,
    values2: Optional[Sequence[float]] = None,
    method: Optional[str] = None,
    threads: Optional[int] = None,
) -> List[Dict[str, Any]]:
    """One record per grid point (the swept values, the metrics, ``error``)."""

def read_tolerances(text: str) -> Dict[str, Dict[str, Any]]: ...
def _monte_carlo_batch(
    params: Parameters,
    tolerances: Mapping[str, Mapping[str, Any]],
    start: int,
    stop: int,
    scenario: str = "profile",
    seed: int = 0,
    method: Optional[str] = None,
    threads: Optional[int] = None,
) -> Dict[str, Any]: ...
def _fit(
    params: Parameters,
    keys: List[Tuple[str, Optional[float], Optional[float]]],
    path: Optional[str] = None,
    columns: Optional[List[Tuple[str, List[float]]]] = None,
    channels: List[str] = ...,
    weights: List[Tuple[str, float]] = ...,
    starts: int = 1,
    seed: int = 0,
    max_iterations: int = 50,
) -> Dict[str, Any]: ...
