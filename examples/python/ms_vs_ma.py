"""MS vs MA at equal travel time (69 s on a12-exit), planned and tracked.

    PYTHONPATH=build/python python3 examples/python/ms_vs_ma.py [OUT_DIR]

Prints the comfort figures of both plans and their closed-loop drives, saves
both run directories under OUT_DIR (default output/python-example) and, when
matplotlib is installed, draws their speed and lateral acceleration there.
"""
import sys
from pathlib import Path

import calmride

out = Path(sys.argv[1] if len(sys.argv) > 1 else "output/python-example")
runs = {}
for objective in ("ms", "ma"):
    plan = calmride.plan("a12-exit", objective=objective, target_time=69.0)
    drive = calmride.track(plan, controller="stanley", model="tire")
    drive.save(out / objective)
    runs[objective] = (plan, drive)

print(f"{'':4} {'T (s)':>7} {'D_MS':>8} {'D_MA':>8} {'MSDV':>6} {'MSI 30 laps':>12} {'verdict':>10}")
for objective, (plan, drive) in runs.items():
    s, f = plan.summary, drive.feasibility
    msi = f["sickness"]["msi_laps_pct"]
    print(f"{objective:4} {s['travel_time_s']:7.2f} {s['d_ms']:8.2f} {s['d_ma']:8.2f} {s['msdv']:6.2f} "
          f"{msi['planned']:5.2f} / {msi['achieved']:5.2f} {drive.verdict:>10}")
print("(MSI: predicted % sick after 30 laps, planned / achieved)")

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib not installed: no figure drawn")
    sys.exit(0)

fig, (speed, lateral) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
for objective, (plan, drive) in runs.items():
    speed.plot(plan.t, plan.v, label=f"{objective} planned")
    speed.plot(drive.achieved["t"], drive.achieved["v"], "--", label=f"{objective} achieved")
    lateral.step(plan.t, plan.ay, where="post", label=f"{objective} planned")
speed.set_ylabel("v (m/s)")
lateral.set_ylabel("a_y (m/s²)")
lateral.set_xlabel("t (s)")
speed.legend(loc="best")
lateral.legend(loc="best")
fig.savefig(out / "ms_vs_ma.png", dpi=120)
print("written", out / "ms_vs_ma.png")
