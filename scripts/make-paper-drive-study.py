#!/usr/bin/env python3
"""Writes app/studies/paper-drive.json: Table I's nine (Tp, Ts) for MS and MA,
each at the weight whose open-loop receding-horizon plan takes the paper's
travel time (75 s MS, 69 s MA; docs/RESULTS.md), planned open loop (mode rh)
and driven closed loop (mode drive) with nominal estimation noise, with Ipopt
and with calmride's solver, at the default deadline Ts."""
import json
import os

# W per (objective, Tp, Ts) from docs/RESULTS.md's Table I (receding_study, --target-time).
WEIGHTS = {
    "ms": {(3, 0.1): 4.279, (3, 0.2): 4.402, (3, 0.5): 4.669, (4, 0.1): 4.303, (4, 0.2): 4.382, (4, 0.5): 4.529,
           (5, 0.1): 4.353, (5, 0.2): 4.378, (5, 0.5): 4.397},
    "ma": {(3, 0.1): 8.962, (3, 0.2): 9.018, (3, 0.5): 9.178, (4, 0.1): 9.118, (4, 0.2): 9.134, (4, 0.5): 9.089,
           (5, 0.1): 9.295, (5, 0.2): 9.272, (5, 0.5): 9.075},
}
# Nominal estimation errors (assumed: an RTK-grade fused GNSS/IMU estimate): noise 2 cm, 2 mrad, 0.02 m/s, 0.1 m/s^2 per 100 Hz sample; 20 ms old.
NOMINAL = {"estimation": {"position_noise": 0.02, "heading_noise": 0.002, "speed_noise": 0.02, "accel_noise": 0.1, "latency": 0.02}}

runs = []
for objective, table in WEIGHTS.items():
    for (tp, ts), w in table.items():
        for solver in ("ipopt", "calmride"):
            base = {"scenario": "a12-exit", "objective": objective, "tp": tp, "ts": ts, "weight": w, "solver": solver}
            runs.append(dict(base, mode="rh"))
            runs.append(dict(base, mode="drive", controller="stanley", model="tire", disturbances=NOMINAL, seed=1))
study = {"name": "paper-drive: Table I's nine configurations open loop and in the loop (nominal noise), Ipopt and calmride's solver",
         "runs": runs}
path = os.path.join(os.path.dirname(__file__), "..", "app", "studies", "paper-drive.json")
with open(path, "w") as f:
    json.dump(study, f, indent=1)
    f.write("\n")
print(path, len(runs), "runs")
