"""advisor: design advisor for hydraulic actuators with discrete control, from Python.

A 4/3 spool valve switched by a pulse drives an asymmetric cylinder; ``advisor`` simulates the
braking after the valve closes and finds the design that brakes quickest without exceeding a
pressure limit. The computation is the Rust library's (the same kernel and the same JSON
contract as the ``advisor`` command line, SPEC §4), called directly, never through the binary.

Values are SI floats, or the command line's quantity strings (``mass="47 kg"``,
``opening="0.42mm"``, ``pmax="20.63MPa"``); ``None`` means "none" for an optional parameter
(``throttle_a=None``). Any parameter of ``advisor params`` (see :func:`parameters`) is a keyword.

>>> import advisor
>>> r = advisor.simulate(mass=47, opening=0.42e-3, response_time=0.03)
>>> round(r.metrics["steady_speed_m_s"], 3)
1.015
"""

from __future__ import annotations

import json
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._core import SimulationError

__all__ = [
    "simulate",
    "sweep",
    "optimize",
    "parameters",
    "Result",
    "Trace",
    "InfeasibleError",
    "SimulationError",
    "METRIC_COLUMNS",
]
__version__ = _core.__version__

#: The metric columns of a sweep, in order (SPEC §4).
METRIC_COLUMNS: Tuple[str, ...] = tuple(_core.METRIC_COLUMNS)

Value = Union[float, int, str, None]


class InfeasibleError(RuntimeError):
    """No design meets the limits. ``result`` holds the SPEC §4 object all the same (the
    closest design, its violation, the baseline), as ``advisor optimize`` prints it before
    exiting with status 1."""

    def __init__(self, message: str, result: Dict[str, Any]):
        super().__init__(message)
        self.result = result


class Trace:
    """The time series of a run, sampled at a fixed step: numpy arrays named as the trace
    columns of the command line (``time_s``, ``spool_position_m``, ``position_m``,
    ``velocity_m_s``, ``p1_pa``, ``p2_pa``, ``friction_n``)."""

    COLUMNS = ("time_s", "spool_position_m", "position_m", "velocity_m_s", "p1_pa", "p2_pa", "friction_n")

    def __init__(self, columns: Mapping[str, np.ndarray]):
        self._columns = {k: columns[k] for k in self.COLUMNS}

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self.__dict__["_columns"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __getitem__(self, name: str) -> np.ndarray:
        return self._columns[name]

    def __len__(self) -> int:
        return len(self._columns["time_s"])

    def keys(self) -> Tuple[str, ...]:
        return self.COLUMNS

    def to_frame(self):
        """The trace as a pandas DataFrame (needs pandas: ``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Trace.to_frame() needs pandas: pip install pandas") from e
        return pd.DataFrame(self._columns)

    def __repr__(self) -> str:
        return f"Trace({len(self)} samples, {', '.join(self.COLUMNS)})"


class Result:
    """One simulated design.

    * ``metrics``: dict with the SPEC §2 metrics under their JSON keys (``steady_speed_m_s``,
      ``braking_time_s``, ``peak_pressure_pa``, ``min_pressure_pa``, ``stopping_distance_m``,
      ``speed_fluctuations``, …), exactly the ``metrics`` object of ``advisor simulate
      --format json``.
    * ``warnings``: list of sentences (cavitation, pulse too short, end contact, …).
    * ``trace``: the :class:`Trace` (None when ``trace_step=None``).
    * ``json``: the whole ``simulate --format json`` object (inputs, physics, solver, …).
    """

    def __init__(self, obj: Dict[str, Any], trace: Optional[Trace]):
        self.json = obj
        self.metrics: Dict[str, Any] = obj["metrics"]
        self.warnings: List[str] = obj["warnings"]
        self.solver: Dict[str, Any] = obj["solver"]
        self.trace = trace

    def __repr__(self) -> str:
        m = self.metrics
        return (f"Result(steady speed {m['steady_speed_m_s']:.4f} m/s, braking time "
                f"{m['braking_time_s']:.4f} s, peak {m['peak_pressure_pa'] / 1e6:.3f} MPa, "
                f"{len(self.warnings)} warnings)")


def _params(pulse: Optional[Tuple[Value, Value]], params: Mapping[str, Value]) -> Dict[str, Value]:
    out = dict(params)
    if pulse is not None:
        on, off = pulse
        out["pulse_on"], out["pulse_off"] = on, off
    return out


def simulate(problem: Optional[str] = None, *, pulse: Optional[Tuple[Value, Value]] = None,
             trace_step: Optional[float] = 1e-4, timing: bool = False,
             **params: Value) -> Result:
    """Simulate one design: the pulse scenario of SPEC §2 and its braking metrics.

    ``problem`` is a problem file (TOML, as ``advisor simulate --problem``); without it the
    paper's problem is used. Keywords set any parameter (``mass=47``, ``opening="0.42mm"``,
    ``response_time=0.03``, ``physics="realistic"``, ``response_model="first-order"``,
    ``throttle_a="10mm2"``, ``direction="retract"``…); ``pulse=(t_on, t_off)``. The trace is
    sampled every ``trace_step`` seconds (None: no trace). ``timing=True`` adds the wall time
    (``solver["wall_time_s"]``), as ``advisor simulate --timing``; without it the same call
    gives the same result, bit for bit.

    Raises ``ValueError`` naming the parameter for bad input, :class:`SimulationError` when
    the rod reaches an end of the stroke or the integrator fails.
    """
    text, columns = _core.simulate(_params(pulse, params), problem, trace_step, timing)
    return Result(json.loads(text), Trace(columns) if columns is not None else None)


def sweep(axes: Mapping[str, Union[str, Iterable[Value]]], problem: Optional[str] = None, *,
          pulse: Optional[Tuple[Value, Value]] = None, **params: Value) -> Dict[str, Any]:
    """Sweep the cartesian grid of ``axes`` in parallel (all cores, the GIL released).

    ``axes`` maps a parameter name to its values: a list (``[17, 27, 37]``,
    ``["0.12mm", "0.32mm"]``, ``[None, 5e-6]`` for an optional one, ``["ramp",
    "first-order"]`` for a choice) or the command line's list text (``"0ms..50ms:11"``). The
    last axis varies fastest. Keywords fix other parameters for every point.

    Returns columns, one entry per point: the varied inputs under their SI names
    (``mass_kg``, ``opening_m``, … as numpy arrays; choices as lists of str), the metric
    columns of :data:`METRIC_COLUMNS` (numpy float arrays, NaN where a point failed), ``error``
    (None, or why the point failed) and ``warnings`` (a list per point).
    """
    return _core.sweep(list(axes.items()), _params(pulse, params), problem)


def optimize(pmax: Value, problem: Optional[str] = None, *, speed: Value = None,
             objective: str = "braking-time", tmax: Value = None, stroke_margin: Value = None,
             free: Optional[Sequence[str]] = None,
             bounds: Optional[Mapping[str, Tuple[Value, Value]]] = None, seed: int = 1,
             timing: bool = False, pulse: Optional[Tuple[Value, Value]] = None, **params: Value) -> Dict[str, Any]:
    """Find the fastest-braking design under a peak-pressure limit (``advisor optimize``).

    ``pmax`` in Pa or as text (``"20.63MPa"``); ``speed`` the required steady speed (default:
    the baseline's highest speed under pmax); ``objective`` ``"braking-time"`` or ``"speed"``
    (then ``tmax`` limits the braking time); ``free`` the design variables (default
    ``opening, response_time, throttle_a, throttle_b``) with optional ``bounds={"opening":
    ("0.3mm", "0.5mm")}``; ``seed`` of the space-filling sample. Keywords set the problem's
    parameters (``mass=47``, ``physics="realistic"``…). ``timing=True`` adds ``wall_time_s``
    (``advisor optimize --timing``).

    Returns the SPEC §4 object as a dict (``feasible``, ``required_speed_m_s``, ``design``,
    ``metrics``, ``baseline``, ``frontier``, ``evaluations``, …), the same as ``advisor
    optimize --format json``. Raises :class:`InfeasibleError` (with ``.result``) when no design
    meets the limits, ``ValueError`` for bad input.
    """
    text, feasible, message = _core.optimize(
        pmax, _params(pulse, params), problem, speed, objective, tmax, stroke_margin,
        None if free is None else list(free), None if bounds is None else dict(bounds), seed,
        timing)
    result = json.loads(text)
    if not feasible:
        raise InfeasibleError(message, result)
    return result


def parameters() -> List[Dict[str, Any]]:
    """Every numeric parameter as ``advisor params`` lists it: name, SI unit, default (None:
    absent by default), allowed range and meaning."""
    return [dict(name=n, unit=u, default=d, allowed=a, doc=doc)
            for (n, u, d, a, doc) in _core.parameters()]
