"""Type stubs of the compiled module advisor._core (see advisor/__init__.py for the API)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

__version__: str
METRIC_COLUMNS: List[str]

class SimulationError(RuntimeError):
    """The run failed physically (end of stroke) or numerically."""

def simulate(
    params: Dict[str, Any], problem_file: Optional[str] = ..., trace_step: Optional[float] = ...
) -> Tuple[str, Optional[Dict[str, np.ndarray]]]: ...
def sweep(
    axes: List[Tuple[str, Any]], params: Dict[str, Any], problem_file: Optional[str] = ...
) -> Dict[str, Any]: ...
def optimize(
    pmax: Any,
    params: Dict[str, Any],
    problem_file: Optional[str] = ...,
    speed: Any = ...,
    objective: str = ...,
    tmax: Any = ...,
    stroke_margin: Any = ...,
    free: Optional[Sequence[str]] = ...,
    bounds: Optional[Dict[str, Tuple[Any, Any]]] = ...,
    seed: int = ...,
) -> Tuple[str, bool, str]: ...
def parameters() -> List[Tuple[str, str, Optional[float], str, str]]: ...
