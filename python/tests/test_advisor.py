"""pytest suite of the Python package: the API, its units and errors, parallel sweeps without
the GIL, and one kernel / one contract against the command line (bit for bit)."""

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import advisor

SPEC_METRICS = ["steady_speed_m_s", "braking_time_s", "peak_pressure_pa", "min_pressure_pa",
                "stopping_distance_m", "speed_fluctuations"]
ROOT = Path(__file__).resolve().parents[2]
ADVISOR_BIN = Path(os.environ.get("ADVISOR_BIN", ROOT / "target" / "release" / "advisor"))

# Three designs from the paper's box: (keywords, the same design as CLI flags).
DESIGNS = [
    ({}, []),
    ({"mass": 47, "opening": 0.42e-3, "response_time": 0.03},
     ["--mass", "47kg", "--opening", "0.42mm", "--response-time", "30ms"]),
    ({"mass": "57 kg", "opening": "0.52mm", "response_time": "20ms",
      "response_model": "first-order", "physics": "realistic"},
     ["--mass", "57kg", "--opening", "0.52mm", "--response-time", "20ms",
      "--response-model", "first-order", "--physics", "realistic"]),
]


def cli_json(*args):
    if not ADVISOR_BIN.exists():
        pytest.skip(f"no CLI binary at {ADVISOR_BIN} (set ADVISOR_BIN)")
    out = subprocess.run([str(ADVISOR_BIN), *args, "--format", "json"], capture_output=True, text=True)
    return out.returncode, json.loads(out.stdout)


def test_simulate_fig4_has_the_spec_metrics_and_a_trace():
    r = advisor.simulate()
    assert set(SPEC_METRICS) <= set(r.metrics)
    assert r.metrics["steady_speed_m_s"] == pytest.approx(0.7919, abs=1e-4)
    assert r.metrics["peak_pressure_pa"] == pytest.approx(13.05e6, rel=1e-3)
    assert any("cavitate" in w for w in r.warnings)
    t = r.trace
    assert isinstance(t.time_s, np.ndarray) and len(t) == len(t.p2_pa) > 6000
    assert t.time_s[1] - t.time_s[0] == pytest.approx(1e-4)
    # the braking peak of the trace is the metric's, to the sampling
    assert t.p2_pa.max() == pytest.approx(r.metrics["peak_pressure_pa"], rel=2e-3)
    assert advisor.simulate(trace_step=None).trace is None


def test_to_frame_gives_a_dataframe_when_pandas_is_installed():
    pd = pytest.importorskip("pandas")
    f = advisor.simulate(trace_step=1e-3).trace.to_frame()
    assert isinstance(f, pd.DataFrame)
    assert list(f.columns) == list(advisor.Trace.COLUMNS)


def test_unit_strings_and_si_floats_give_the_same_run():
    a = advisor.simulate(mass=47, opening=0.42e-3, response_time=0.03, trace_step=None)
    b = advisor.simulate(mass="47 kg", opening="0.42mm", response_time="30ms", trace_step=None)
    assert a.metrics == b.metrics


def test_bad_input_raises_value_error_naming_the_parameter():
    with pytest.raises(ValueError, match="mass.*out of range"):
        advisor.simulate(mass=-3)
    with pytest.raises(ValueError, match=r"pump_pressure.*did you mean 6.3MPa"):
        advisor.simulate(pump_pressure=6.3)
    with pytest.raises(ValueError, match=r"'mas'.*did you mean 'mass'"):
        advisor.simulate(mas=47)
    with pytest.raises(ValueError, match="opening.*parsec"):
        advisor.simulate(opening="3 parsec")
    with pytest.raises(ValueError, match="response_model.*ramp | first-order | instant"):
        advisor.simulate(response_model="slow")
    with pytest.raises(ValueError, match="pmax"):
        advisor.optimize(pmax=-1, mass=47)


def test_end_of_stroke_is_a_simulation_error():
    with pytest.raises(advisor.SimulationError, match="end of the stroke"):
        advisor.simulate(initial_position="0.79m", pulse=("10ms", "1s"))


def test_sweep_returns_numpy_columns_in_grid_order_equal_to_single_runs():
    cols = advisor.sweep({"mass": [27, "47kg"], "opening": "0.32mm,0.42mm"}, response_time=0.02)
    assert list(cols["mass_kg"]) == [27, 27, 47, 47]
    assert list(cols["opening_m"]) == pytest.approx([0.32e-3, 0.42e-3] * 2)
    for name in advisor.METRIC_COLUMNS:
        assert isinstance(cols[name], np.ndarray) and cols[name].shape == (4,)
    assert cols["error"] == [None] * 4
    one = advisor.simulate(mass=47, opening="0.42mm", response_time=0.02, trace_step=None)
    assert cols["braking_time_s"][3] == one.metrics["braking_time_s"]
    assert cols["peak_pressure_pa"][3] == one.metrics["peak_pressure_pa"]


def test_a_failed_point_is_a_row_with_its_error():
    cols = advisor.sweep({"initial_position": [0.4, 0.79]}, pulse=("10ms", "300ms"))
    assert cols["error"][0] is None and "end of the stroke" in cols["error"][1]
    assert np.isnan(cols["braking_time_s"][1])


def test_sweep_releases_the_gil():
    count = [0]
    done = threading.Event()

    def spin():
        while not done.is_set():
            count[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    time.sleep(0.05)
    before = count[0]
    started = time.time()
    advisor.sweep({"mass": list(np.linspace(17, 57, 12)), "opening": "0.12mm..0.52mm:10"})
    elapsed = time.time() - started
    during = count[0] - before
    done.set()
    t.join()
    # With the GIL held the spinning thread would stand still for the whole sweep.
    assert elapsed > 0.02 and during > 1000, (elapsed, during)


def test_optimize_returns_the_spec_object():
    r = advisor.optimize(pmax=20.63e6, mass=47)
    assert r["feasible"] is True
    assert r["required_speed_m_s"] == pytest.approx(1.0148, abs=1e-3)
    assert set(r["design"]) >= {"opening_m", "response_time_s", "throttle_a_m2", "throttle_b_m2"}
    assert r["metrics"]["peak_pressure_pa"] <= 20.63e6
    assert r["baseline"]["metrics"]["braking_time_s"] > r["metrics"]["braking_time_s"]
    assert advisor.optimize(pmax="20.63MPa", mass="47 kg")["design"] == r["design"]


def test_no_feasible_design_raises_infeasible_error_with_the_result():
    # No design keeps 1 MPa, below the 6.3 MPa supply at a stall: no baseline to take the speed
    # from, a subclass, and the message says why nothing can.
    with pytest.raises(advisor.NoBaselineError, match="no baseline.*supply pressure at every stall"):
        advisor.optimize(pmax="1MPa", mass=47)
    # With a speed to design for, nothing keeps it either: no design meets the limits.
    with pytest.raises(advisor.InfeasibleError, match="no design meets the limits") as e:
        advisor.optimize(pmax="1MPa", mass=47, speed="0.3m/s")
    assert e.value.result["feasible"] is False


def test_parameters_list_every_name_of_the_cli():
    names = {p["name"] for p in advisor.parameters()}
    assert {"mass", "opening", "response_time", "throttle_a", "bulk_modulus"} <= names


@pytest.mark.parametrize("keywords,flags", DESIGNS)
def test_simulate_is_the_cli_bit_for_bit(keywords, flags):
    code, cli = cli_json("simulate", *flags)
    assert code == 0
    assert advisor.simulate(trace_step=None, **keywords).json == cli


# The optimize question three ways (the README's headline, its envelope run, the speed
# objective), through Python and the command line: the same object, bit for bit.
OPTIMIZE_CASES = [
    (dict(pmax=20.63e6, mass=47), ["--pmax", "20.63MPa", "--mass", "47"]),
    (dict(pmax="20.63MPa", mass="17kg..57kg", direction="extend,retract",
          uncertain={"bulk_modulus": "±15%", "coulomb_friction": "±30%"}),
     ["--pmax", "20.63MPa", "--mass", "17kg..57kg", "--direction", "extend,retract",
      "--uncertain", "bulk_modulus=±15%,coulomb_friction=±30%"]),
    (dict(pmax="20.63MPa", mass=[17, 57], objective="speed", free="opening,response_time",
          samples=50, seed=3),
     ["--pmax", "20.63MPa", "--mass", "17,57kg", "--objective", "speed",
      "--free", "opening,response_time", "--samples", "50", "--seed", "3"]),
]


@pytest.mark.parametrize("keywords,flags", OPTIMIZE_CASES)
def test_optimize_is_the_cli_bit_for_bit(keywords, flags):
    code, cli = cli_json("optimize", *flags)
    assert code == 0
    r = advisor.optimize(**keywords)
    # No wall time unless asked: the same call gives the same object (--timing adds it).
    assert "wall_time_s" not in r
    assert r == cli


def test_optimize_times_only_when_asked():
    assert "wall_time_s" in advisor.optimize(pmax=20.63e6, mass=47, timing=True)


CONTROL_CASES = [
    (dict(pmax="20.63MPa", from_="100mm", target="600mm", mass="17kg..57kg",
          max_evaluations=40),
     ["--pmax", "20.63MPa", "--from", "100mm", "--target", "600mm", "--mass", "17kg..57kg",
      "--max-evaluations", "40"]),
    (dict(pmax="20.63MPa", from_=0.1, target=0.5, mass=[27, 47], switch_by="compare",
          free="opening,response_time", max_evaluations=30),
     ["--pmax", "20.63MPa", "--from", "0.1", "--target", "0.5", "--mass", "27,47kg",
      "--switch-by", "compare", "--free", "opening,response_time", "--max-evaluations", "30"]),
    (dict(pmax="20.63MPa", from_="600mm", target="200mm", mass=37, scan_time="0.5ms",
          tolerance="1mm", max_evaluations=30),
     ["--pmax", "20.63MPa", "--from", "600mm", "--target", "200mm", "--mass", "37",
      "--scan-time", "0.5ms", "--tolerance", "1mm", "--max-evaluations", "30"]),
]


@pytest.mark.parametrize("keywords,flags", CONTROL_CASES)
def test_control_is_the_cli_bit_for_bit(keywords, flags):
    code, cli = cli_json("control", *flags)
    try:
        r = advisor.control(**keywords)
        assert code == 0
    except advisor.InfeasibleError as e:
        assert code == 1
        r = e.result
    assert r == cli


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """A measured series: the paper's run with 20 ml and 10 ml dead volumes, from the CLI."""
    path = tmp_path_factory.mktemp("calib") / "m.csv"
    if not ADVISOR_BIN.exists():
        pytest.skip(f"no CLI binary at {ADVISOR_BIN} (set ADVISOR_BIN)")
    subprocess.run([str(ADVISOR_BIN), "simulate", "--set", "dead_volume_a=20ml",
                    "--set", "dead_volume_b=10ml", "--trace-step", "1ms", "--trace", str(path)],
                   check=True, capture_output=True)
    return str(path)


CALIBRATE_CASES = [
    (dict(free="dead_volume_a"), ["--free", "dead_volume_a"]),
    (dict(free=["dead_volume_a", "dead_volume_b"], bounds={"dead_volume_a": "0..50ml"}),
     ["--free", "dead_volume_a,dead_volume_b", "--bounds", "dead_volume_a=0..50ml"]),
    (dict(free="bulk_modulus", max_iterations=5, mass=37),
     ["--free", "bulk_modulus", "--max-iterations", "5", "--mass", "37"]),
]


@pytest.mark.parametrize("keywords,flags", CALIBRATE_CASES)
def test_calibrate_is_the_cli_bit_for_bit(measured, keywords, flags):
    code, cli = cli_json("calibrate", "--measured", measured, *flags)
    assert code == 0
    assert advisor.calibrate(measured, **keywords) == cli


REPORT_CASES = [
    (dict(pmax="20.63MPa", mass=47), ["--pmax", "20.63MPa", "--mass", "47"]),
    (dict(pmax="20.63MPa", mass=37, no_optimize=True, opening="0.32mm"),
     ["--pmax", "20.63MPa", "--mass", "37", "--no-optimize", "--opening", "0.32mm"]),
    (dict(pmax="15MPa", mass=57, free="opening,response_time"),
     ["--pmax", "15MPa", "--mass", "57", "--free", "opening,response_time"]),
]


@pytest.mark.parametrize("keywords,flags", REPORT_CASES)
def test_report_writes_the_report_and_is_the_cli(tmp_path, keywords, flags):
    code, cli = cli_json("report", *flags, "--out", str(tmp_path / "cli"))
    assert code == 0
    r = advisor.report(out=str(tmp_path / "py"), **keywords)
    assert r == cli
    names = sorted(p.name for p in (tmp_path / "py").iterdir())
    assert "index.html" in names and "report.md" in names and any(n.endswith(".svg") for n in names)
    assert names == sorted(p.name for p in (tmp_path / "cli").iterdir())


def cli_error(*args):
    if not ADVISOR_BIN.exists():
        pytest.skip(f"no CLI binary at {ADVISOR_BIN} (set ADVISOR_BIN)")
    out = subprocess.run([str(ADVISOR_BIN), *args], capture_output=True, text=True)
    assert out.returncode == 2, out
    # The error line (a note about a doubtful value may come before it).
    error = [line for line in out.stderr.splitlines() if line.startswith("error: ")]
    return error[-1].removeprefix("error: ")


# What the command line refuses, Python refuses with the same message, the setting named as
# the keyword: (call, keywords, CLI arguments, the flag and the keyword the message names).
REFUSED = [
    ("optimize", dict(pmax="20.63MPa", samples=-5), ["--pmax", "20.63MPa", "--samples", "-5"],
     "--samples", "samples"),
    ("optimize", dict(pmax="20.63MPa", seed=-1), ["--pmax", "20.63MPa", "--seed", "-1"],
     "--seed", "seed"),
    ("optimize", dict(pmax="20.63MPa", seed=2 ** 70),
     ["--pmax", "20.63MPa", "--seed", str(2 ** 70)], "--seed", "seed"),
    ("optimize", dict(pmax="20.63MPa", free="xyz"), ["--pmax", "20.63MPa", "--free", "xyz"],
     "--free", "free"),
    ("optimize", dict(pmax=-1), ["--pmax", "-1"], "--pmax", "pmax"),
    ("optimize", dict(pmax="20.63MPa", mass="-3kg"), ["--pmax", "20.63MPa", "--mass", "-3kg"],
     "--mass", "mass"),
    ("optimize", dict(pmax="20.63MPa", uncertain="bulk_modulus=±500%"),
     ["--pmax", "20.63MPa", "--uncertain", "bulk_modulus=±500%"],
     "--uncertain bulk_modulus", 'uncertain["bulk_modulus"]'),
    ("optimize", dict(pmax="20.63MPa", bounds={"opening": "1mm..2m"}),
     ["--pmax", "20.63MPa", "--bounds", "opening=1mm..2m"],
     "--bounds opening", 'bounds["opening"]'),
    ("optimize", dict(pmax="20.63MPa", mass=47, bounds={"throttle_a": "1mm2..5mm2"},
                      free="opening"),
     ["--pmax", "20.63MPa", "--mass", "47", "--bounds", "throttle_a=1mm2..5mm2",
      "--free", "opening"], "--bounds throttle_a", 'bounds["throttle_a"]'),
    ("simulate", dict(pump_pressure=6.3), ["--set", "pump_pressure=6.3"],
     "--set pump_pressure", "pump_pressure"),
    ("control", dict(pmax="20.63MPa", from_="100mm", target="100.001mm", mass=37),
     ["--pmax", "20.63MPa", "--from", "100mm", "--target", "100.001mm", "--mass", "37"],
     "--target", "target"),
    ("control", dict(pmax="20.63MPa", from_="100mm", target="600mm", tolerance="1m"),
     ["--pmax", "20.63MPa", "--from", "100mm", "--target", "600mm", "--tolerance", "1m"],
     "--target", "target"),
]


@pytest.mark.parametrize("call,keywords,args,flag,keyword", REFUSED)
def test_python_refuses_what_the_cli_refuses_with_the_same_message(call, keywords, args, flag,
                                                                    keyword):
    message = cli_error(call, *args)
    with pytest.raises(ValueError) as e:
        getattr(advisor, call)(**keywords)
    assert flag in message
    spelled = message.replace(flag, keyword).replace("--from", "from_").replace("--free", "free")
    assert str(e.value) == spelled


def test_wrong_types_and_silent_ignores_are_value_errors():
    with pytest.raises(ValueError, match="problem"):
        advisor.simulate(problem=5)
    with pytest.raises(ValueError, match="axes"):
        advisor.sweep([("mass", [47])])
    with pytest.raises(ValueError, match="mass.*both"):
        advisor.sweep({"mass": [17, 47]}, mass=30)
    with pytest.raises(ValueError, match="'no_such'"):
        advisor.optimize(pmax="20.63MPa", no_such=3)
    with pytest.raises(ValueError, match="trace_step"):
        advisor.simulate(trace_step="1 s")
    # The command line's choices are checked by the library for Python (clap does it there).
    with pytest.raises(ValueError, match="objective.*fast.*braking-time, settling-time, speed"):
        advisor.optimize(pmax="20.63MPa", objective="fast")
    # A name given as one string is the one name, not its letters: only the opening is free (the
    # real-oil check then caps it below the required speed: a result, with the design).
    with pytest.raises(advisor.InfeasibleError) as e:
        advisor.optimize(pmax="20.63MPa", mass=47, free="opening")
    assert e.value.result["design"]["response_time_s"] == 0


def test_a_bare_pressure_hint_is_offered_only_when_it_would_be_accepted():
    with pytest.raises(ValueError) as e:
        advisor.optimize(pmax=-1)
    assert "did you mean" not in str(e.value)
    with pytest.raises(ValueError, match="did you mean 20.63MPa"):
        advisor.optimize(pmax=20.63)


def test_simulate_is_reproducible_and_times_only_when_asked():
    a, b = advisor.simulate(trace_step=None), advisor.simulate(trace_step=None)
    assert a.json == b.json and "wall_time_s" not in a.solver
    assert advisor.simulate(trace_step=None, timing=True).solver["wall_time_s"] > 0


def test_the_notebook_example_runs(tmp_path):
    script = Path(__file__).resolve().parents[1] / "examples" / "braking_study.py"
    out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                         check=True).stdout
    assert "fastest" not in out and "required speed 1.01" in out
