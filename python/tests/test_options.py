"""The package's keywords are the requests' option names (the library's lists, the same ones
the command line's flags and the server's keys are checked against), or problem parameters."""

import inspect

import advisor
from advisor import _core

# Keywords of the package's own: where the problem and the report come from, the wall time,
# and `constant_lead` (the control request's rule, by another name), `from_` (`from`).
OWN = {"problem", "out", "timing", "no_optimize", "constant_lead", "measured", "axes", "params",
       "options"}


def _parameters():
    return {p["name"] for p in advisor.parameters()} | set(_core.CHOICES)


def test_every_keyword_is_an_option_of_its_request_or_a_parameter():
    params = _parameters()
    scenario = set(_core.OPTIONS["scenario"])
    for fn, request in [(advisor.simulate, "simulate"), (advisor.sweep, "sweep"),
                        (advisor.optimize, "optimize"), (advisor.control, "control"),
                        (advisor.calibrate, "calibrate"), (advisor.report, "optimize")]:
        options = set(_core.OPTIONS[request])
        for name in inspect.signature(fn).parameters:
            name = "from" if name == "from_" else name
            assert name in options | params | scenario | OWN, (fn.__name__, name)


def test_the_trace_step_default_is_the_librarys():
    default = inspect.signature(advisor.simulate).parameters["trace_step"].default
    assert default == _core.DEFAULT_TRACE_STEP_S == 1e-4
