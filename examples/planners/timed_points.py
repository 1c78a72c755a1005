#!/usr/bin/env python3
"""A planner for `calmride drive --planner-cmd` (docs/PROTOCOL.md), timed form.

Drives the lane centre at a curvature-limited speed (lateral acceleration at
most 1.5 m/s^2) and answers with timed world points (t, x, y, v) every 2 m, as
a trajectory planner that knows nothing of stations would. Python's standard
library only.
"""
import json
import math
import sys

from lane_centre import speed_profile

SPACING = 2.0  # m between answered points


def resample(stations, s_from):
    """Lane-centre points every SPACING metres from s_from, linear between stations."""
    out, k, s = [], 0, s_from
    while s <= stations[-1]["s"] + 1e-9:
        while k + 2 < len(stations) and stations[k + 1]["s"] < s:
            k += 1
        a, b = stations[k], stations[k + 1]
        u = min(max((s - a["s"]) / (b["s"] - a["s"]), 0.0), 1.0)
        point = {key: a[key] + u * (b[key] - a[key]) for key in ("x", "y", "curvature", "v_min", "v_max")}
        point["s"] = s
        out.append(point)
        s += SPACING
    if stations[-1]["s"] - out[-1]["s"] > 1e-3:  # the last station: the route end when it is in view
        out.append(dict(stations[-1]))
    return out


def plan(request):
    state = request["state"]
    points = resample(request["stations"], state["s"])
    if len(points) < 2:
        points = resample(request["stations"], request["stations"][-1]["s"] - SPACING)
    speeds = speed_profile(points, state["v"], a_lat=1.5)
    t, out = request["t"], []
    for k, (p, v) in enumerate(zip(points, speeds)):
        if k:
            q = points[k - 1]
            t += math.hypot(p["x"] - q["x"], p["y"] - q["y"]) / (0.5 * (v + speeds[k - 1]))
        out.append({"t": t, "x": p["x"], "y": p["y"], "v": v})
    return {"type": "plan", "seq": request["seq"], "points": out}


if __name__ == "__main__":
    import lane_centre
    lane_centre.main(plan, "timed-points")
