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
    with pytest.raises(advisor.InfeasibleError, match="no design meets the limits") as e:
        advisor.optimize(pmax="1MPa", mass=47)
    assert e.value.result["feasible"] is False


def test_parameters_list_every_name_of_the_cli():
    names = {p["name"] for p in advisor.parameters()}
    assert {"mass", "opening", "response_time", "throttle_a", "bulk_modulus"} <= names


@pytest.mark.parametrize("keywords,flags", DESIGNS)
def test_simulate_is_the_cli_bit_for_bit(keywords, flags):
    code, cli = cli_json("simulate", *flags)
    assert code == 0
    r = advisor.simulate(trace_step=None, **keywords)
    assert r.metrics == cli["metrics"]
    # The same warnings, typed; their sentences name settings as each door spells them
    # (`--physics realistic` on the command line, `physics = realistic` here).
    typed = lambda ds: [{k: v for k, v in d.items() if k != "message"} for d in ds]
    assert typed(r.json["diagnostics"]) == typed(cli["diagnostics"])
    assert len(r.warnings) == len(cli["warnings"])
    for k in ("steps", "rhs_evaluations", "jacobian_evaluations"):
        assert r.solver[k] == cli["solver"][k]
    assert r.json["inputs"] == cli["inputs"] and r.json["physics"] == cli["physics"]


def test_optimize_is_the_cli_bit_for_bit():
    code, cli = cli_json("optimize", "--pmax", "20.63MPa", "--mass", "47")
    assert code == 0
    r = advisor.optimize(pmax=20.63e6, mass=47)
    # No wall time unless asked: the same call gives the same object (--timing adds it).
    assert "wall_time_s" not in r and "wall_time_s" not in cli
    # Bit for bit but for the warnings' sentences, which name settings as each door spells
    # them; their typed form is the same.
    typed = lambda ds: [{k: v for k, v in d.items() if k != "message"} for d in ds]
    assert typed(r.pop("diagnostics")) == typed(cli.pop("diagnostics"))
    assert len(r.pop("warnings")) == len(cli.pop("warnings"))
    assert r == cli
    assert "wall_time_s" in advisor.optimize(pmax=20.63e6, mass=47, timing=True)


def test_simulate_is_reproducible_and_times_only_when_asked():
    a, b = advisor.simulate(trace_step=None), advisor.simulate(trace_step=None)
    assert a.json == b.json and "wall_time_s" not in a.solver
    assert advisor.simulate(trace_step=None, timing=True).solver["wall_time_s"] > 0


def test_the_notebook_example_runs(tmp_path):
    script = Path(__file__).resolve().parents[1] / "examples" / "braking_study.py"
    out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                         check=True).stdout
    assert "fastest" not in out and "required speed 1.01" in out
