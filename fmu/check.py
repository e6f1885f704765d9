"""The FMU checked by a real importer: FMPy validates it, then simulates it with the problem's
pulse as a time-table input at a 0.02 ms communication step, and the result is compared with
`advisor simulate --trace` of the same design.

Criteria: braking peak within 0.5 %, final position within 0.1 mm, steady speed
within 0.1 %. Designs: the paper's Fig. 4 case, two more from the paper's box (one ramp, one
first-order spool, set as FMU parameters), and Fig. 4 with the realistic physics set as
parameters (vapour cavitation, entrained air, end stops).

    python fmu/check.py ADVISOR_BINARY FMU_FILE

Run by fmu/check.sh, which builds both and installs FMPy into a virtual environment.
"""

import ctypes
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

STEP_S = 2e-5
OUTPUTS = ["position_m", "velocity_m_s", "p1_pa", "p2_pa", "spool_position_m", "friction_n"]

# name, FMU start values, the same design as `advisor simulate` flags
DESIGNS = [
    ("fig4 (37 kg, 0.32 mm, instant)", {}, []),
    (
        "47 kg, 0.42 mm, ramp 30 ms",
        {"mass": 47.0, "opening": 0.42e-3, "response_time": 0.03},
        ["--mass", "47kg", "--opening", "0.42mm", "--response-time", "30ms"],
    ),
    (
        "57 kg, 0.52 mm, first-order 20 ms",
        {"mass": 57.0, "opening": 0.52e-3, "response_time": 0.02, "response_model": 2},
        ["--mass", "57kg", "--opening", "0.52mm", "--response-time", "20ms",
         "--response-model", "first-order"],
    ),
    (
        "fig4, realistic physics as parameters",
        # cavitation = vapour (enumeration value 3), the realistic preset's values one by one
        {"cavitation": 3, "vapour_pressure": -0.1e6, "air_fraction": 0.005,
         "end_stop_stiffness": 1e9, "end_stop_damping": 1e5},
        ["--physics", "realistic"],
    ),
]

# braking peak, final position, steady speed
LIMITS = {"peak": 5e-3, "final_position_m": 1e-4, "speed": 1e-3}


def cli(advisor, flags, trace):
    out = subprocess.run(
        [advisor, "simulate", *flags, "--format", "json", "--trace", str(trace),
         "--trace-step", "0.02ms"],
        check=True, capture_output=True, text=True,
    ).stdout
    rows = np.genfromtxt(trace, delimiter=",", names=True)
    return json.loads(out), rows


def pulse_table(t_on, t_off, t_end):
    t = [0.0, t_on, t_on, t_off, t_off, t_end]
    u = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0]
    f = [0.0] * len(t)
    return np.array(list(zip(t, u, f)), dtype=[("time", np.float64), ("spool_command", np.float64),
                                              ("external_force_n", np.float64)])


def steady_speed(t, x, t_off, window=0.02):
    """(x(t_off) - x(t_off - 20 ms)) / 20 ms, as SPEC §2 defines it, on the samples."""
    return (np.interp(t_off, t, x) - np.interp(t_off - window, t, x)) / window


def misuse(fmu, md):
    """The packed FMU's library driven through ctypes as a careless host would: terminate, free,
    free again, then step the freed instance. The host must survive, and the calls on the freed
    instance answer fmi3Error (3). (Through FMPy's FMU3Slave the second freeInstance cannot be
    tried: FMPy unloads the library in freeInstance, so its second call jumps into unmapped
    code whatever the FMU does.)"""
    unzipped = Path(extract(fmu))
    lib = ctypes.CDLL(str(next((unzipped / "binaries").glob("*/*.so"))))
    lib.fmi3InstantiateCoSimulation.restype = ctypes.c_void_p
    lib.fmi3InstantiateCoSimulation.argtypes = [
        ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_bool, ctypes.c_bool,
        ctypes.c_bool, ctypes.c_bool, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p,
        ctypes.c_void_p, ctypes.c_void_p]
    for f in ["fmi3Terminate", "fmi3ExitInitializationMode", "fmi3FreeInstance"]:
        getattr(lib, f).argtypes = [ctypes.c_void_p]
    lib.fmi3EnterInitializationMode.argtypes = [
        ctypes.c_void_p, ctypes.c_bool, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
        ctypes.c_double]
    flag, last = ctypes.c_bool(), ctypes.c_double()
    lib.fmi3DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool] + [
        ctypes.c_void_p] * 4
    step = lambda inst, t: lib.fmi3DoStep(inst, t, 1e-3, True, ctypes.byref(flag),
                                          ctypes.byref(flag), ctypes.byref(flag), ctypes.byref(last))
    resources = str(unzipped / "resources") + "/"
    inst = lib.fmi3InstantiateCoSimulation(b"misuse", md.instantiationToken.encode(),
                                           resources.encode(), False, False, False, False,
                                           None, 0, None, None, None)
    statuses = [lib.fmi3EnterInitializationMode(inst, False, 0.0, 0.0, False, 0.0),
                lib.fmi3ExitInitializationMode(inst), step(inst, 0.0), lib.fmi3Terminate(inst)]
    lib.fmi3FreeInstance(inst)
    lib.fmi3FreeInstance(inst)
    after = [step(inst, 1e-3), lib.fmi3Terminate(inst)]
    ok = inst is not None and statuses == [0, 0, 0, 0] and after == [3, 3]
    print(f"misuse through ctypes: terminate, free, free, then step and terminate the freed "
          f"instance: {after} (fmi3Error is 3), host alive: {'ok' if ok else 'FAILED'}")
    return ok


def main():
    advisor, fmu = sys.argv[1], sys.argv[2]
    problems = validate_fmu(fmu)
    if problems:
        print("fmpy.validation found problems:")
        for p in problems:
            print("  -", p)
        return 1
    md = read_model_description(fmu)
    exp = md.defaultExperiment
    print(f"fmpy.validation: {fmu} is valid (FMI {md.fmiVersion}, {len(md.modelVariables)} variables, "
          f"default experiment 0 -> {exp.stopTime} s, step {exp.stepSize} s)")
    t_on, t_off = 0.010, 0.210
    failed = 0
    print(f"{'design':40} {'peak FMU':>12} {'peak CLI':>12} {'diff':>10} {'x_end diff':>10} "
          f"{'speed diff':>11} {'braking FMU/CLI':>16} {'wall':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        for k, (name, start, flags) in enumerate(DESIGNS):
            ref, rows = cli(advisor, flags, Path(tmp) / f"cli{k}.csv")
            t_end = float(exp.stopTime)
            started = time.time()
            res = simulate_fmu(
                fmu, fmi_type="CoSimulation", start_time=0.0, stop_time=t_end,
                step_size=STEP_S, output_interval=STEP_S, start_values=start,
                input=pulse_table(t_on, t_off, t_end), output=OUTPUTS,
            )
            wall = time.time() - started
            t = res["time"]
            after = t >= t_off
            peak_fmu = np.maximum(res["p1_pa"], res["p2_pa"])[after].max()
            peak_cli = ref["metrics"]["peak_pressure_pa"]
            d_peak = abs(peak_fmu - peak_cli) / peak_cli
            x_cli = np.interp(t_end, rows["time_s"], rows["position_m"])
            d_x = abs(res["position_m"][-1] - x_cli)
            v_fmu = steady_speed(t, res["position_m"], t_off)
            v_cli = ref["metrics"]["steady_speed_m_s"]
            d_v = abs(v_fmu - v_cli) / abs(v_cli)
            moving = t[(np.abs(res["velocity_m_s"]) > 1e-3) & after]
            braking_fmu = (moving[-1] - t_off) if moving.size else 0.0
            ok = d_peak < LIMITS["peak"] and d_x < LIMITS["final_position_m"] and d_v < LIMITS["speed"]
            failed += not ok
            print(f"{name:40} {peak_fmu / 1e6:9.4f} MPa {peak_cli / 1e6:8.4f} MPa {100 * d_peak:8.4f} % "
                  f"{1e3 * d_x:7.4f} mm {100 * d_v:9.1e} % {braking_fmu:7.4f}/{ref['metrics']['braking_time_s']:.4f} s "
                  f"{wall:5.1f}s {'ok' if ok else 'FAILED'}")
    misuse_ok = misuse(fmu, md)
    limits = f"peak {100 * LIMITS['peak']} %, final position {1e3 * LIMITS['final_position_m']} mm, steady speed {100 * LIMITS['speed']} %"
    if failed:
        print(f"FMU vs CLI: {failed} of {len(DESIGNS)} designs outside the limits ({limits})")
        return 1
    print(f"FMU vs CLI: all {len(DESIGNS)} designs within the limits ({limits})")
    return 0 if misuse_ok else 1


if __name__ == "__main__":
    sys.exit(main())
