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
    "report",
    "calibrate",
    "control",
    "parameters",
    "Result",
    "Trace",
    "InfeasibleError",
    "NoBaselineError",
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


class NoBaselineError(InfeasibleError):
    """No instant-spool design meets the limits, so there is no baseline to take the speed
    requirement from (``outcome`` ``"no_baseline"``): give ``speed`` (or ``tmax`` for the speed
    objective) yourself. An :class:`InfeasibleError`, so code catching that catches this."""


def _calibration(calibrated: Any) -> Any:
    """A calibration as the request takes it: the dict :func:`calibrate` returns, or the path
    of the file ``advisor calibrate --out FILE`` (or ``calibrate(out=...)``) wrote, read as
    the command line reads it (within its size limit; a key given twice is a ``ValueError``)."""
    if calibrated is None or isinstance(calibrated, Mapping):
        return calibrated
    return json.loads(_core.read_json("calibrated", calibrated))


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


def _options(given: Mapping[str, Any], params: Mapping[str, Value]) -> Dict[str, Any]:
    """The keywords of a call as the request's settings: the options given (``None``: the
    library's default) and the problem's parameters (``None``: absent)."""
    out = {k: v for k, v in given.items() if v is not None}
    out.update(params)
    return out


def _answer(text: str, status: int, message: str) -> Dict[str, Any]:
    result = json.loads(text)
    if status == 1:
        if result.get("outcome") == "no_baseline":
            raise NoBaselineError(message, result)
        raise InfeasibleError(message, result)
    return result


def simulate(problem: Optional[str] = None, *, pulse: Optional[Tuple[Value, Value]] = None,
             trace_step: Optional[Value] = _core.DEFAULT_TRACE_STEP_S, timing: bool = False,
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
    kw = _options({"pulse": pulse, "trace_step": trace_step}, params)
    text, columns = _core.simulate(problem, kw, timing)
    return Result(json.loads(text), Trace(columns) if columns is not None else None)


def sweep(axes: Mapping[str, Union[str, Iterable[Value]]], problem: Optional[str] = None, *,
          pulse: Optional[Tuple[Value, Value]] = None, **params: Value) -> Dict[str, Any]:
    """Sweep the cartesian grid of ``axes`` in parallel (all cores, the GIL released).

    ``axes`` maps a parameter name to its values: a list (``[17, 27, 37]``,
    ``["0.12mm", "0.32mm"]``, ``[None, 5e-6]`` for an optional one, ``["ramp",
    "first-order"]`` for a choice) or the command line's list text (``"0ms..50ms:11"``). The
    last axis varies fastest. Keywords fix other parameters for every point (a parameter both
    swept and fixed is refused).

    Returns columns, one entry per point: the varied inputs under their SI names
    (``mass_kg``, ``opening_m``, … as numpy arrays; choices as lists of str), the metric
    columns of :data:`METRIC_COLUMNS` (numpy float arrays, NaN where a point failed), ``error``
    (None, or why the point failed) and ``warnings`` (a list per point).
    """
    return _core.sweep(problem, axes, _options({"pulse": pulse}, params))


def optimize(pmax: Value, problem: Optional[str] = None, *, mass: Any = None,
             direction: Any = None, uncertain: Any = None, speed: Value = None,
             objective: Optional[str] = None, tmax: Value = None, stroke_margin: Value = None,
             free: Any = None, bounds: Optional[Mapping[str, Any]] = None,
             samples: Optional[int] = None, seed: Optional[int] = None,
             allow_cavitation: bool = False, timing: bool = False,
             pulse: Optional[Tuple[Value, Value]] = None, calibrated: Any = None,
             calibrated_k: Value = None, **params: Value) -> Dict[str, Any]:
    """Find the fastest-braking design under a peak-pressure limit (``advisor optimize``).

    ``pmax`` in Pa or as text (``"20.63MPa"``). The envelope the design must hold over:
    ``mass`` one mass, a list (``[17, 37, 57]``, ``"17,37,57kg"``) or an interval
    (``"17kg..57kg"``); ``direction`` ``"extend"``, ``"retract"`` or both
    (``"extend,retract"``, ``["extend", "retract"]``); ``uncertain`` the box of uncertain
    parameters (``{"bulk_modulus": "±15%", "coulomb_friction": "±30%"}`` or
    ``"bulk_modulus=±15%"``). ``speed`` the required steady speed (default: the baseline's
    highest speed under pmax), or a band the answer stays inside (``"0.9m/s..1.1m/s"`` or
    ``(0.9, 1.1)``); ``calibrated`` the engineer's measured machine, the dict :func:`calibrate`
    returns or the file ``advisor calibrate --out FILE`` wrote: its values replace the
    problem's and each spans ``calibrated_k`` (default 2) standard errors in the envelope; ``objective`` ``"braking-time"`` (default), ``"settling-time"`` or ``"speed"`` (then
    ``tmax`` limits the braking time); ``free`` the design variables (default ``opening,
    response_time, throttle_a, throttle_b``, less those given a value by a keyword) with
    optional ``bounds={"opening": ("0.3mm", "0.5mm")}``; ``samples`` a Monte Carlo check of the
    answer (default 0); ``seed`` of the space-filling sample and the draws (default 1);
    ``allow_cavitation=True`` waives the real-oil check. Keywords set the problem's parameters
    (``physics="realistic"``, ``opening="0.4mm"``…). ``timing=True`` adds ``wall_time_s``.

    Returns the ``advisor optimize --format json`` object as a dict, the same bytes. Raises
    :class:`InfeasibleError` (with ``.result``) when no design meets the limits
    (:class:`NoBaselineError` when there is no baseline to take the speed from), ``ValueError``
    for bad input (with the command line's message, the setting named as the keyword).
    """
    kw = _options(dict(pmax=pmax, mass=mass, direction=direction, uncertain=uncertain,
                       speed=speed, objective=objective, tmax=tmax, stroke_margin=stroke_margin,
                       free=free, bounds=bounds, samples=samples, seed=seed, pulse=pulse,
                       allow_cavitation=allow_cavitation or None,
                       calibrated=_calibration(calibrated), calibrated_k=calibrated_k), params)
    return _answer(*_core.optimize(problem, kw, timing))


def report(pmax: Value, out: str, problem: Optional[str] = None, *, no_optimize: bool = False,
           timing: bool = False, **options: Any) -> Dict[str, Any]:
    """Optimise as :func:`optimize` (the same keywords) and write the design report into the
    folder ``out`` (``index.html``, ``report.md`` and its SVG figures), as ``advisor report
    --out`` does: the folder is named (not ``"."`` or ``""``), holds nothing but a report's files
    (else ``ValueError`` before the search) and is replaced whole once the report is complete;
    ``no_optimize=True`` reports the problem's own design. Returns the optimize object."""
    kw = _options({"pmax": pmax}, options)
    return _answer(*_core.report(problem, out, kw, no_optimize, timing))


def control(pmax: Value, from_: Value, target: Value, problem: Optional[str] = None, *,
            mass: Any = None, direction: Any = None, tolerance: Value = None,
            scan_time: Value = None, io_delay: Value = None, switch_by: Optional[str] = None,
            uncertain: Any = None, free: Any = None, stroke_margin: Value = None,
            mass_points: Optional[int] = None, max_evaluations: Optional[int] = None,
            allow_cavitation: bool = False, constant_lead: bool = False,
            calibrated: Any = None, calibrated_k: Value = None,
            **params: Value) -> Dict[str, Any]:
    """Design the valve settings and the switch-off rule that stop the rod on ``target`` for
    every load (``advisor control``; ``constant_lead=True`` is ``advisor optimize --objective
    cycle-time``, one lead per direction).

    ``from_`` (``from`` is a Python keyword) and ``target`` the move (``"100mm"``, ``0.6``;
    a target range ``"300mm..600mm"``, its ends and middle, or ``"300mm..600mm:5"``, proves
    every target of it: the program's braking positions);
    ``pmax`` the peak limit; ``mass`` the envelope (a list, or a range ``"17kg..57kg"`` with
    ``mass_points`` masses, default 3); ``direction`` default the move's own, ``"extend,retract"``
    for the move and its return; ``tolerance`` default ±0.5 mm; the PLC's timing: ``scan_time``
    (default 1 ms), ``io_delay`` (default 0), ``switch_by`` ``"scan"`` or ``"compare"``;
    ``uncertain``, ``free``, ``allow_cavitation``, ``calibrated``, ``calibrated_k`` as in
    :func:`optimize`.

    Returns the ``advisor control --format json`` object (the rule file's keys and the results)
    as a dict; raises :class:`InfeasibleError` (with ``.result``) when no design lands every
    point within the tolerance.
    """
    kw = _options({"from": from_, "target": target, "pmax": pmax, "mass": mass,
                   "direction": direction, "tolerance": tolerance, "scan_time": scan_time,
                   "io_delay": io_delay, "switch_by": switch_by, "uncertain": uncertain,
                   "free": free, "stroke_margin": stroke_margin, "mass_points": mass_points,
                   "max_evaluations": max_evaluations,
                   "allow_cavitation": allow_cavitation or None,
                   "calibrated": _calibration(calibrated), "calibrated_k": calibrated_k}, params)
    return _answer(*_core.control(problem, kw, constant_lead))


def calibrate(measured: str, free: Any, problem: Optional[str] = None, *,
              bounds: Optional[Mapping[str, Any]] = None, max_iterations: Optional[int] = None,
              out: Optional[str] = None, **params: Value) -> Dict[str, Any]:
    """Fit parameters of the scenario to a measured series (``advisor calibrate``).

    ``measured`` is the CSV file (``time_s`` and any of the trace columns); ``free`` the
    parameters to fit (``"dead_volume_a,dead_volume_b"`` or a list), with optional
    ``bounds={"dead_volume_a": "0..50cm3"}``; keywords set the scenario's parameters (the start
    values). Returns the ``advisor calibrate --format json`` object: the fitted values, their
    standard errors, the fit before and after. ``out`` also writes it to that file, as
    ``advisor calibrate --out FILE`` does (the file ``optimize(calibrated=...)`` reads): written
    whole or not at all, a link followed to its target, a device or a named pipe written into.
    """
    kw = _options(dict(free=free, bounds=bounds, max_iterations=max_iterations), params)
    return json.loads(_core.calibrate(problem, measured, kw, out))


def parameters() -> List[Dict[str, Any]]:
    """Every numeric parameter as ``advisor params`` lists it: name, SI unit, default (None:
    absent by default), allowed range and meaning."""
    return [dict(name=n, unit=u, default=d, allowed=a, doc=doc)
            for (n, u, d, a, doc) in _core.parameters()]
