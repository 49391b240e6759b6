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
    @staticmethod
    def describe(key: str) -> Dict[str, Any]: ...
    def to_dict(self) -> Dict[str, Union[float, int, bool, str]]: ...
    def copy(self) -> "Parameters": ...
    def __getitem__(self, key: str) -> Union[float, int, bool, str]: ...
    def __setitem__(self, key: str, value: Union[float, int, bool, str]) -> None: ...
    def __contains__(self, key: str) -> bool: ...
    def __eq__(self, other: object) -> bool: ...

class Model:
    """A model: parts connected at nodes by name, with a parameter set per chain."""

    @staticmethod
    def from_file(path: Union[str, "os.PathLike[str]"]) -> "Model": ...
    @staticmethod
    def from_toml(
        text: str, path: Optional[Union[str, "os.PathLike[str]"]] = None
    ) -> "Model": ...
    @staticmethod
    def reference(parameters: Optional[Parameters] = None) -> "Model": ...
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> Optional[str]: ...
    @property
    def text(self) -> str: ...
    @property
    def settings(self) -> List[str]: ...
    @property
    def states(self) -> List[str]: ...
    @property
    def inputs(self) -> List[str]: ...
    @property
    def signals(self) -> List[str]: ...
    @property
    def chains(self) -> List[str]: ...
    @property
    def parameters(self) -> List[str]: ...
    def with_settings(
        self, settings: Union[Mapping[str, Union[float, int, bool, str]], Sequence[str]]
    ) -> "Model": ...
    def __getitem__(self, key: str) -> Union[float, int, bool, str]: ...
    def __eq__(self, other: object) -> bool: ...

class Node:
    """A node of a model under construction, by name."""

    name: str
    def __init__(self, name: str) -> None: ...

class DriveChain:
    """A drive chain to add: geared or direct, on its own parameter set or the shared one."""

    kind: str
    def __init__(
        self,
        parameters: Optional[Parameters] = None,
        kind: str = "geared",
        set: Optional[str] = None,
    ) -> None: ...

class Chain:
    """A drive chain added to a builder: its nodes."""

    name: str
    housing: Node
    nut: Node
    rod: Node
    surface: Node

NodeLike = Union[Node, str]
ValueLike = Union[float, int, str, Mapping[str, Any]]

class ModelBuilder:
    """Builds a model part by part, as the model file declares it."""

    def __init__(self, parameters: Optional[Parameters] = None, name: str = "model") -> None: ...
    @property
    def ground(self) -> Node: ...
    def parameter_set(self, name: str, parameters: Parameters) -> None: ...
    def mass(self, name: str, mass: ValueLike) -> Node: ...
    def add(
        self,
        name: str,
        chain: DriveChain,
        surface: Optional[NodeLike] = None,
        command: Optional[str] = None,
        command_rate: Optional[str] = None,
    ) -> Chain: ...
    def spring_damper(
        self,
        name: str,
        from_: NodeLike,
        to: NodeLike,
        stiffness: ValueLike,
        damping: Optional[ValueLike] = None,
    ) -> None: ...
    def aerodynamic_load(
        self,
        name: str,
        node: NodeLike,
        stiffness: Optional[ValueLike] = None,
        constant_force: Optional[ValueLike] = None,
        input: Optional[str] = None,
    ) -> None: ...
    def alias(self, alias: str, target: str) -> None: ...
    def to_toml(self) -> str: ...
    def build(self) -> Model: ...

Subject = Union[Parameters, Model]

def _simulate(
    params: Subject,
    scenario: str,
    command: Any = None,
    method: Optional[str] = None,
    rtol: Optional[float] = None,
    atol: Optional[float] = None,
    fixed_step: float = 1e-4,
    trace: bool = True,
    faults: Sequence[str] = (),
    repeat: Optional[int] = None,
    detection_threshold: Optional[float] = None,
    drive_efficiency: Optional[float] = None,
    mission: bool = False,
) -> Tuple[
    Dict[str, Optional[float]],
    Dict[str, float],
    npt.NDArray[np.float64],
    Dict[str, npt.NDArray[np.float64]],
    Dict[str, Dict[str, Optional[float]]],
    Optional[str],
]: ...
def modes(
    params: Subject,
    keep_clearance: bool = False,
    keep_gear_losses: bool = False,
    keep_friction: bool = False,
    keep_inert_states: bool = False,
) -> Dict[str, Any]:
    """``structural`` and ``closed_loop``: lists of mode records (``freq_hz``,
    ``damping_ratio``, ``damped_freq_hz``, ``participation``); ``real_poles``,
    ``series_formula_hz``, ``structural_stable``, ``closed_loop_stable``, ``unstable_poles``
    (``structural`` and ``closed_loop``: the growing eigenvalues, ``re`` and ``im``)."""

def bode(
    params: Subject,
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
    params: Subject,
    keep_clearance: bool = False,
    keep_gear_losses: bool = False,
    keep_friction: bool = False,
    keep_inert_states: bool = False,
    *,
    loop: Optional[Union[str, Tuple[str, str]]] = None,
) -> Dict[str, Optional[float]]:
    """``gain_margin_db``, ``phase_margin_deg``, ``crossover_hz``, ``phase_crossover_hz`` of
    the position loop of the chain ``loop`` (default: the only chain's), or of the loop
    ``(error signal, feedback)``."""

def sweep(
    params: Subject,
    key: str,
    values: Sequence[float],
    scenario: str,
    key2: Optional[str] = None,
    values2: Optional[Sequence[float]] = None,
    method: Optional[str] = None,
    threads: Optional[int] = None,
) -> List[Dict[str, Any]]:
    """One record per grid point (the swept values, the metrics as ``ema sweep --json`` has
    them, None where one is not finite, and ``error``)."""

def read_tolerances(text: str) -> Dict[str, Dict[str, Any]]: ...
def _monte_carlo_batch(
    params: Subject,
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
