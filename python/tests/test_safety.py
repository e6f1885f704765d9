"""The Python door as safe as the command line: bounded inputs (files, traces), the documented
errors for every wrong type or value, interruptible long calls, and a fuzz of the entry points.

Each reproducer of the adversarial pass is a test with the outcome it has now. The fuzz runs a
fixed-seed set of examples by default; ``ADVISOR_FUZZ_EXAMPLES=N`` runs a longer one (the
equivalent of the Rust suite's ``--ignored`` fuzz)."""

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import advisor

# The documented outcomes of a call: a result, or one of these.
DOCUMENTED = (ValueError, advisor.InfeasibleError, advisor.SimulationError)
FUZZ_EXAMPLES = int(os.environ.get("ADVISOR_FUZZ_EXAMPLES", "150"))


def run_python(code, limit_bytes=None, timeout=60):
    """Run `code` in a fresh interpreter (optionally under an address-space limit, as `ulimit
    -v`); returns (returncode, stdout, stderr, seconds)."""

    def limit():
        if limit_bytes is not None:
            import resource
            resource.setrlimit(resource.RLIMIT_AS, (limit_bytes, limit_bytes))

    start = time.monotonic()
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                         text=True, timeout=timeout, preexec_fn=limit)
    return out.returncode, out.stdout, out.stderr, time.monotonic() - start


# `ulimit -v 4000000` (KiB): what used to abort or exhaust memory is a ValueError within 2 s.
ULIMIT_V_BYTES = 4_000_000 * 1024


@pytest.mark.parametrize("call", [
    "advisor.simulate(problem='/dev/zero')",
    "advisor.simulate(trace_step=1e-10)",
    "advisor.simulate(trace_step=1e-9)",
])
def test_unbounded_inputs_are_value_errors_under_a_memory_limit(call):
    code = f"""
        import time, advisor
        start = time.monotonic()
        try:
            {call}
        except ValueError as e:
            print("ValueError", round(time.monotonic() - start, 3), e)
    """
    rc, out, err, _ = run_python(code, limit_bytes=ULIMIT_V_BYTES)
    assert rc == 0, err
    assert out.startswith("ValueError"), (out, err)
    seconds = float(out.split()[1])
    assert seconds < 2.0, out


def test_the_refusal_of_a_fine_trace_names_the_smallest_step():
    with pytest.raises(ValueError, match=r"trace_step.*smallest step for this run is trace_step"):
        advisor.simulate(trace_step=1e-9)
    with pytest.raises(ValueError, match=r"trace_step: -1 s is out of range, allowed \(0, 100 ms\]"):
        advisor.simulate(trace_step=-1)
    # Text with a unit is a quantity, as on the command line (it used to be a TypeError).
    assert len(advisor.simulate(trace_step="0.1ms").trace.time_s) > 1000


def test_input_files_are_read_within_the_library_bounds(tmp_path):
    big = tmp_path / "big.toml"
    with open(big, "wb") as f:
        f.truncate(65 * 1024 * 1024)
    with pytest.raises(ValueError, match=r"problem .*big.toml: larger than 64 MiB"):
        advisor.simulate(problem=str(big))
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"mass = 4\xff7")
    with pytest.raises(ValueError, match=r"problem .*bin.toml: not UTF-8 text"):
        advisor.simulate(problem=str(binary))
    with pytest.raises(ValueError, match=r"problem .*missing.toml"):
        advisor.simulate(problem=str(tmp_path / "missing.toml"))
    measured = tmp_path / "m.csv"
    with open(measured, "wb") as f:
        f.truncate(65 * 1024 * 1024)
    with pytest.raises(ValueError, match=r"measured .*m.csv: larger than 64 MiB"):
        advisor.calibrate(str(measured), free="bulk_modulus")


@pytest.mark.parametrize("call,match", [
    (lambda: advisor.optimize(pmax="20.63MPa", seed=-1), "seed"),
    (lambda: advisor.optimize(pmax="20.63MPa", seed=2 ** 70), "seed"),
    (lambda: advisor.optimize(pmax="20.63MPa", samples=2 ** 80), "samples"),
    (lambda: advisor.simulate(problem=5), "problem"),
    (lambda: advisor.sweep([("mass", [47])]), "axes"),
    (lambda: advisor.sweep({"mass": object()}), "mass"),
    (lambda: advisor.simulate(mass=[1, 2]), "mass"),
    (lambda: advisor.simulate(mass={"a": 1}), "mass"),
    (lambda: advisor.simulate(mass=b"47"), "mass"),
    (lambda: advisor.simulate(mass=float("nan")), "mass"),
    (lambda: advisor.simulate(mass=True), "mass"),
    (lambda: advisor.simulate(response_model=3), "response_model"),
    (lambda: advisor.optimize(pmax="20.63MPa", free=["opening", 3]), "free"),
    (lambda: advisor.optimize(pmax="20.63MPa", bounds=5), "bounds"),
    (lambda: advisor.control(pmax="20.63MPa", from_=None, target="600mm"), "from_"),
])
def test_wrong_types_are_value_errors_naming_the_keyword(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_a_hint_is_offered_only_when_the_hinted_value_is_accepted():
    with pytest.raises(ValueError) as e:
        advisor.optimize(pmax=-1)
    assert "did you mean" not in str(e.value)


# A long call interrupted DELAY s in (SIGINT, as Ctrl-C sends it).
INTERRUPTED = """
    import signal, threading, time, os, advisor
    # Python installs its Ctrl-C handler only where SIGINT is not ignored, and a shell starts
    # a background job (`cmd &`, nohup) with SIGINT ignored: install it here, so the test
    # sends its signal to the same handler wherever it is started from.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    def interrupt():
        time.sleep({DELAY})
        global sent
        sent = time.monotonic()
        os.kill(os.getpid(), signal.SIGINT)
    threading.Thread(target=interrupt, daemon=True).start()
    try:
        {CALL}
        print("finished")
    except KeyboardInterrupt:
        print("KeyboardInterrupt", round(time.monotonic() - sent, 3))
    # The library runs again after an interrupt.
    print("again", advisor.simulate().metrics["braking_time_s"] > 0)
"""


@pytest.mark.parametrize("delay,call", [
    # A 100 000-point sweep (about a minute on two cores), 2 s in.
    (2.0, 'advisor.sweep({"mass": "17kg..57kg:400", "opening": "0.1mm..1mm:250"})'),
    (1.0, 'advisor.optimize(pmax="20.63MPa", mass="17kg..57kg", direction="extend,retract", '
          'uncertain={"bulk_modulus": "±15%"}, samples=20000)'),
    (1.0, 'advisor.control(pmax="20.63MPa", from_="100mm", target="600mm", mass="17kg..57kg")'),
])
def test_sigint_into_a_long_call_raises_keyboard_interrupt_within_a_second(delay, call):
    code = INTERRUPTED.replace("{DELAY}", str(delay)).replace("{CALL}", call)
    rc, out, err, _ = run_python(code, timeout=300)
    assert rc == 0, err
    lines = out.split("\n")
    assert lines[0].startswith("KeyboardInterrupt"), out
    assert float(lines[0].split()[1]) < 1.0, out
    assert lines[1] == "again True", out


# ---- the fuzz: random types and values must give a result or a documented error ----

PARAMS = [p["name"] for p in advisor.parameters()]
values = st.one_of(
    st.none(), st.booleans(), st.integers(), st.integers(min_value=2 ** 63, max_value=2 ** 90),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(["47kg", "0.3mm", "-1MPa", "1e400", "nan", "inf", "17kg..57kg", "ramp",
                     "realistic", "extend,retract", "±15%", "0..1:3", "1mm..", "..", "=",
                     "10ms", "1e-300 s", "50%"]),
    st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=3), st.integers(),
                                                         max_size=2),
    st.binary(max_size=4), st.tuples(st.integers(), st.text(max_size=2)),
)
FUZZ = settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True,
                suppress_health_check=list(HealthCheck))


def outcome(call):
    try:
        call()
    except DOCUMENTED:
        pass


@FUZZ
@given(st.dictionaries(st.sampled_from(PARAMS + ["trace_step", "pulse", "no_such"]), values,
                       max_size=3))
def test_fuzz_simulate(kwargs):
    outcome(lambda: advisor.simulate(**kwargs))


@FUZZ
@given(st.dictionaries(st.sampled_from(PARAMS), values, min_size=1, max_size=2), values)
def test_fuzz_sweep(axes, fixed):
    if any(isinstance(v, str) and ":" in v for v in axes.values()):
        # A counted range is bounded by the grid's point limit; keep the examples fast.
        axes = {k: v for k, v in axes.items() if not (isinstance(v, str) and ":" in v)}
    outcome(lambda: advisor.sweep(axes or {"mass": [47]}, opening=fixed))


OPTIMIZE_OPTIONS = ["mass", "direction", "uncertain", "speed", "objective", "tmax",
                    "stroke_margin", "free", "bounds", "samples", "seed", "allow_cavitation"]


@settings(max_examples=max(FUZZ_EXAMPLES // 5, 20), deadline=None, derandomize=True,
          suppress_health_check=list(HealthCheck))
@given(st.sampled_from(OPTIMIZE_OPTIONS), values, values)
def test_fuzz_optimize_options(name, value, pmax):
    # A bad pmax keeps most examples at validation; the valid ones run a real search.
    outcome(lambda: advisor.optimize(pmax=pmax, **{name: value}))


CONTROL_OPTIONS = ["mass", "tolerance", "stroke_margin", "free", "uncertain", "scan_time",
                   "io_delay", "switch_by", "mass_points", "max_evaluations"]


@settings(max_examples=max(FUZZ_EXAMPLES // 5, 20), deadline=None, derandomize=True,
          suppress_health_check=list(HealthCheck))
@given(st.sampled_from(CONTROL_OPTIONS), values, values)
def test_fuzz_control_options(name, value, target):
    # A small search budget (unless fuzzed) keeps the valid examples to a second or two.
    kwargs = {"mass_points": 2, "max_evaluations": 8, name: value}
    outcome(lambda: advisor.control(pmax="20.63MPa", from_="100mm", target=target, **kwargs))


# ---- inputs bounded as the server's are; outputs written as the command line writes them ----

@pytest.mark.parametrize("call", [
    "advisor.simulate(mass=x)",
    "advisor.optimize(pmax='20.63MPa', uncertain=x)",
    "advisor.sweep({'mass': x})",
    "advisor.simulate(uncertain={'a': x})",
])
def test_a_value_nested_without_end_is_a_value_error_not_a_crash(call):
    # In a fresh interpreter: a stack overflow would kill it (SIGSEGV), not this test run.
    code = f"""
        import advisor
        x = []
        for i in range(10000):
            x = [x]
        try:
            {call}
        except ValueError as e:
            print("ValueError", e)
    """
    rc, out, err, _ = run_python(code)
    assert rc == 0, (rc, err)
    assert out.startswith("ValueError") and "nested deeper than 128 levels" in out, out


def test_nesting_up_to_the_servers_limit_reaches_the_reader():
    x = 47
    for _ in range(100):
        x = [x]
    # Within the limit: the reader's own refusal (a list is not a mass), naming the keyword.
    with pytest.raises(ValueError, match=r"^mass: (?!.*nested)"):
        advisor.simulate(mass=x)


def test_numpy_scalars_are_their_python_counterparts_and_complex_is_refused():
    import numpy as np
    with pytest.raises(ValueError, match="mass"):
        advisor.simulate(mass=True)
    with pytest.raises(ValueError, match="mass") as e:
        advisor.simulate(mass=np.bool_(True))
    with pytest.raises(ValueError, match="mass: a complex number"):
        advisor.simulate(mass=1 + 0j)
    for z in (np.complex128(47), np.complex64(47)):
        with pytest.raises(ValueError, match="mass: a (complex number|numpy complex64)"):
            advisor.simulate(mass=z)
    base = advisor.simulate(mass=47).metrics
    assert advisor.simulate(mass=np.float64(47)).metrics == base
    assert advisor.simulate(mass=np.int64(47)).metrics == base
    assert advisor.simulate(mass=np.array(47.0)).metrics == base
    # An array is its list.
    a = advisor.sweep({"mass": np.array([27.0, 37.0])})
    assert list(a["mass_kg"]) == [27.0, 37.0]


@pytest.mark.parametrize("call,match", [
    (lambda: advisor.simulate(timing="yes"), "timing: expected True or False, got str"),
    (lambda: advisor.optimize(pmax="20.63MPa", timing=1), "timing: expected True or False"),
    (lambda: advisor.report("20.63MPa", out=None), "out: expected a path"),
    (lambda: advisor.report("20.63MPa", out=5), "out: expected a path"),
    (lambda: advisor.report("20.63MPa", out="r", no_optimize="no"), "no_optimize"),
    (lambda: advisor.control(pmax="20.63MPa", from_="100mm", target="600mm",
                             constant_lead="yes"), "constant_lead"),
    (lambda: advisor.calibrate(5, free="bulk_modulus"), "measured: expected a path"),
    (lambda: advisor.optimize(pmax="20.63MPa", calibrated=5), "calibrated: expected a path"),
])
def test_every_wrong_type_is_a_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_a_key_given_twice_is_refused_naming_it(tmp_path):
    class Name(str):
        """A str that Python keeps apart from an equal one (its own hash)."""
        def __hash__(self):
            return 1
    d = {"bulk_modulus": "±15%", Name("bulk_modulus"): "±10%"}
    assert len(d) == 2
    with pytest.raises(ValueError, match='uncertain: the key "bulk_modulus" is given twice'):
        advisor.optimize(pmax="20.63MPa", uncertain=d)
    cal = tmp_path / "cal.json"
    cal.write_text('{"a": 1, "a": 2}')
    with pytest.raises(ValueError, match=r'calibrated .*cal.json: not JSON \(duplicate key "a"'):
        advisor.optimize(pmax="20.63MPa", calibrated=str(cal))


@pytest.mark.parametrize("out", [".", "", "..", "mine"])
def test_report_obeys_the_folder_rules_of_report_out(tmp_path, monkeypatch, out):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "index.html").write_text("someone else's page")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(ValueError, match=r"^out "):
        advisor.report("20.63MPa", out=out, mass=47, no_optimize=True)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
    assert (tmp_path / "index.html").read_text() == "someone else's page"


def test_report_replaces_an_old_report_whole_through_a_link(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "index.html").write_text("old")
    (real / "old-figure.svg").write_text("old")
    (tmp_path / "link").symlink_to(real)
    advisor.report("20.63MPa", out=str(tmp_path / "link"), mass=47, no_optimize=True)
    assert (tmp_path / "link").is_symlink()
    names = sorted(p.name for p in real.iterdir())
    assert "index.html" in names and "report.md" in names and "old-figure.svg" not in names
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_calibrate_out_writes_the_command_lines_file_through_links_and_into_pipes(tmp_path):
    import threading
    measured = tmp_path / "m.csv"
    subprocess.run([os.environ.get("ADVISOR_BIN", "advisor"), "simulate", "--trace",
                    str(measured), "--trace-step", "1ms", "--set", "bulk_modulus=1.5GPa"],
                   check=True, capture_output=True)
    cli = tmp_path / "cli.json"
    subprocess.run([os.environ.get("ADVISOR_BIN", "advisor"), "calibrate", "--measured",
                    str(measured), "--free", "bulk_modulus", "--out", str(cli)],
                   check=True, capture_output=True)
    target, link = tmp_path / "target.json", tmp_path / "link.json"
    target.write_text("old")
    link.symlink_to(target.name)
    result = advisor.calibrate(str(measured), free="bulk_modulus", out=str(link))
    assert link.is_symlink()
    assert target.read_bytes() == cli.read_bytes()
    assert result == json.loads(cli.read_text())
    # The file it wrote is the calibration optimize reads.
    assert advisor.optimize(pmax="20.63MPa", calibrated=str(link))["feasible"] in (True, False)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="named pipe with no reader"):
        advisor.calibrate(str(measured), free="bulk_modulus", out=str(fifo))
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()))
    reader.start()
    for _ in range(200):
        try:
            advisor.calibrate(str(measured), free="bulk_modulus", out=str(fifo))
            break
        except ValueError:
            time.sleep(0.01)
    reader.join(timeout=30)
    assert got == [cli.read_bytes()]
    assert stat_is_fifo(fifo)
    with pytest.raises(ValueError, match="same file as measured"):
        advisor.calibrate(str(measured), free="bulk_modulus", out=str(measured))


def stat_is_fifo(path):
    import stat
    return stat.S_ISFIFO(os.lstat(path).st_mode)
