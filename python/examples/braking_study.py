# %% [markdown]
# # Braking study of a discrete hydraulic actuator, from Python
#
# A notebook-style script (cells marked `# %%`, as Jupyter, VS Code and Spyder read them):
# simulate the paper's Fig. 4 case, sweep mass and opening in parallel, and ask for the
# fastest-braking design under a 20.63 MPa limit at 47 kg. Run it as a script too:
# `python python/examples/braking_study.py`.

# %%
import numpy as np

import advisor

r = advisor.simulate()  # the paper's problem: 37 kg, 0.32 mm, instant spool
print(r)
for w in r.warnings:
    print("warning:", w)

# %% The time history as numpy arrays (or a DataFrame with pandas installed)
t = r.trace
i = np.argmax(t.p2_pa)
print(f"peak p2 {t.p2_pa[i] / 1e6:.2f} MPa at t = {t.time_s[i]:.4f} s, "
      f"lowest p1 {t.p1_pa.min() / 1e6:.2f} MPa")
try:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, sharex=True)
    ax[0].plot(t.time_s, t.velocity_m_s)
    ax[0].set_ylabel("v, m/s")
    ax[1].plot(t.time_s, t.p1_pa / 1e6, label="p1")
    ax[1].plot(t.time_s, t.p2_pa / 1e6, label="p2")
    ax[1].set_ylabel("p, MPa")
    ax[1].set_xlabel("t, s")
    ax[1].legend()
    fig.savefig("fig4.png")
except ImportError:
    pass

# %% The same design with realistic physics, units as on the command line
real = advisor.simulate(mass="37 kg", opening="0.32mm", physics="realistic", trace_step=None)
print(f"realistic physics: peak {real.metrics['peak_pressure_pa'] / 1e6:.2f} MPa")

# %% The paper's 5 masses x 5 openings, in parallel
grid = advisor.sweep({"mass": [17, 27, 37, 47, 57], "opening": "0.12mm..0.52mm:5"})
peak = grid["peak_pressure_pa"].reshape(5, 5) / 1e6
print("peak pressure, MPa (rows: mass 17..57 kg, columns: opening 0.12..0.52 mm)")
print(np.array2string(peak, precision=2))

# %% The fastest-braking design under 20.63 MPa at 47 kg
best = advisor.optimize(pmax="20.63MPa", mass=47)
d, m, b = best["design"], best["metrics"], best["baseline"]["metrics"]
print(f"required speed {best['required_speed_m_s']:.4f} m/s: opening {d['opening_m'] * 1e3:.4f} mm, "
      f"t_sp {d['response_time_s'] * 1e3:.2f} ms -> braking {m['braking_time_s']:.4f} s "
      f"(baseline {b['braking_time_s']:.4f} s), peak {m['peak_pressure_pa'] / 1e6:.2f} MPa")
