#!/usr/bin/env python3
"""A planner for `calmride drive --planner-cmd` (docs/PROTOCOL.md), station form.

Keeps the lane centre (blending from the car's offset over the first 15 m) at
the fastest speed that keeps lateral acceleration below A_LAT and speed within
the stations' limits, reached and left at A_ACCEL / A_BRAKE. Python's standard
library only.
"""
import json
import math
import sys

A_LAT = 2.0     # m/s^2, lateral acceleration in curves
A_ACCEL = 1.0   # m/s^2
A_BRAKE = 1.5   # m/s^2
BLEND = 15.0    # m, from the car's offset to the lane centre


def speed_profile(stations, v_start, a_lat=A_LAT):
    """Curvature- and limit-capped speeds at `stations`, from v_start on."""
    s = [st["s"] for st in stations]
    cap = []
    for st in stations:
        v = st["v_max"]
        if abs(st["curvature"]) > 1e-9:
            v = min(v, math.sqrt(a_lat / abs(st["curvature"])))
        cap.append(max(v, st["v_min"], 0.5))
    v = list(cap)
    v[0] = max(v_start, 0.5)
    for k in range(1, len(v)):            # what the car can reach accelerating
        v[k] = min(v[k], math.sqrt(v[k - 1] ** 2 + 2 * A_ACCEL * (s[k] - s[k - 1])))
    for k in range(len(v) - 2, 0, -1):    # and braking for what comes
        v[k] = min(v[k], math.sqrt(v[k + 1] ** 2 + 2 * A_BRAKE * (s[k + 1] - s[k])))
    return v


def plan(request):
    state = request["state"]
    ahead = [st for st in request["stations"] if st["s"] > state["s"] + 0.1]
    first = dict(ahead[0] if ahead else request["stations"][-1])
    first["s"] = state["s"]
    stations = [first] + ahead
    speeds = speed_profile(stations, state["v"])
    out = []
    for st, v in zip(stations, speeds):
        blend = max(0.0, 1.0 - (st["s"] - state["s"]) / BLEND)
        out.append({"s": st["s"], "offset": state["offset"] * blend, "v": v})
    return {"type": "plan", "seq": request["seq"], "stations": out}


def main(answer=plan, name="lane-centre"):
    for line in sys.stdin:
        message = json.loads(line)
        if message["type"] == "start":
            print(json.dumps({"type": "ready", "protocol": 1, "name": name}), flush=True)
        elif message["type"] == "plan":
            print(json.dumps(answer(message)), flush=True)
        elif message["type"] == "end":
            return


if __name__ == "__main__":
    main()
