"""Type stubs of the advisor package (docstrings in advisor/__init__.py)."""

from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ._core import SimulationError as SimulationError

__version__: str
METRIC_COLUMNS: Tuple[str, ...]
Value = Union[float, int, str, None]

class InfeasibleError(RuntimeError):
    result: Dict[str, Any]
    def __init__(self, message: str, result: Dict[str, Any]) -> None: ...

class NoBaselineError(InfeasibleError): ...

class Trace:
    COLUMNS: Tuple[str, ...]
    time_s: np.ndarray
    spool_position_m: np.ndarray
    position_m: np.ndarray
    velocity_m_s: np.ndarray
    p1_pa: np.ndarray
    p2_pa: np.ndarray
    friction_n: np.ndarray
    def __init__(self, columns: Mapping[str, np.ndarray]) -> None: ...
    def __getitem__(self, name: str) -> np.ndarray: ...
    def __len__(self) -> int: ...
    def keys(self) -> Tuple[str, ...]: ...
    def to_frame(self) -> Any: ...

class Result:
    json: Dict[str, Any]
    metrics: Dict[str, Any]
    warnings: List[str]
    solver: Dict[str, Any]
    trace: Optional[Trace]
    def __init__(self, obj: Dict[str, Any], trace: Optional[Trace]) -> None: ...

def simulate(
    problem: Optional[str] = ...,
    *,
    pulse: Optional[Tuple[Value, Value]] = ...,
    trace_step: Optional[Value] = ...,
    timing: bool = ...,
    **params: Value,
) -> Result: ...
def sweep(
    axes: Mapping[str, Union[str, Iterable[Value]]],
    problem: Optional[str] = ...,
    *,
    pulse: Optional[Tuple[Value, Value]] = ...,
    **params: Value,
) -> Dict[str, Any]: ...
def optimize(
    pmax: Value,
    problem: Optional[str] = ...,
    *,
    mass: Union[Value, Sequence[Value]] = ...,
    direction: Union[str, Sequence[str], None] = ...,
    uncertain: Union[str, Mapping[str, str], Sequence[str], None] = ...,
    speed: Union[Value, Tuple[Value, Value]] = ...,
    objective: Optional[str] = ...,
    tmax: Value = ...,
    stroke_margin: Value = ...,
    free: Union[str, Sequence[str], None] = ...,
    bounds: Optional[Mapping[str, Union[str, Tuple[Value, Value]]]] = ...,
    samples: Optional[int] = ...,
    seed: Optional[int] = ...,
    allow_cavitation: bool = ...,
    timing: bool = ...,
    pulse: Optional[Tuple[Value, Value]] = ...,
    calibrated: Union[str, Mapping[str, Any], None] = ...,
    calibrated_k: Value = ...,
    **params: Value,
) -> Dict[str, Any]: ...
def report(
    pmax: Value,
    out: str,
    problem: Optional[str] = ...,
    *,
    no_optimize: bool = ...,
    timing: bool = ...,
    **options: Any,
) -> Dict[str, Any]: ...
def calibrate(
    measured: str,
    free: Union[str, Sequence[str]],
    problem: Optional[str] = ...,
    *,
    bounds: Optional[Mapping[str, str]] = ...,
    max_iterations: Optional[int] = ...,
    out: Optional[str] = ...,
    **params: Value,
) -> Dict[str, Any]: ...
def control(
    pmax: Value,
    from_: Value,
    target: Value,
    problem: Optional[str] = ...,
    *,
    mass: Union[Value, Sequence[Value]] = ...,
    direction: Union[str, Sequence[str], None] = ...,
    tolerance: Value = ...,
    scan_time: Value = ...,
    io_delay: Value = ...,
    switch_by: Optional[str] = ...,
    uncertain: Union[str, Mapping[str, str], Sequence[str], None] = ...,
    free: Union[str, Sequence[str], None] = ...,
    stroke_margin: Value = ...,
    mass_points: Optional[int] = ...,
    max_evaluations: Optional[int] = ...,
    allow_cavitation: bool = ...,
    constant_lead: bool = ...,
    calibrated: Union[str, Mapping[str, Any], None] = ...,
    calibrated_k: Value = ...,
    **params: Value,
) -> Dict[str, Any]: ...
def parameters() -> List[Dict[str, Any]]: ...
