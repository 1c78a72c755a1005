#!/usr/bin/env python3
"""Survey OpenDRIVE files: import every driving lane of every road with calmride
(right lanes from the first lane section, left lanes from the last, where a route
along them starts) and compare its route with an independent evaluation of the
lane centre, followed through its lane links.

The reference here shares no code with calmride's reader: the reference line is
integrated from its curvature (line, arc, spiral) or sampled from its cubic
(poly3, paramPoly3, mapped to arc length by a fine polyline; paramPoly3 over its
whole pRange, its arc length scaled to the geometry's length), and the lane centre
is laneOffset plus the widths (or the border) of the lanes out to it. A lane
passes when every route station lies within TOLERANCE of the centre line, over
the part of the road the route covers.

    PYTHONPATH=build/python python3 scripts/opendrive_survey.py FILE.xodr...

Prints one line per file and a total; --lanes lists every refusal and every lane
beyond the tolerance with its distance.
"""
import argparse
import bisect
import math
import sys
import xml.etree.ElementTree as ET

import calmride

TOLERANCE = 0.02  # m
STEP = 0.05  # m between reference samples


def poly(node, key_s, a="a", b="b", c="c", d="d"):
    return (float(node.get(key_s, "0")), float(node.get(a, "0")), float(node.get(b, "0")),
            float(node.get(c, "0")), float(node.get(d, "0")))


def cubic_at(records, s):
    """The record in force at s (the last starting at or before s), evaluated."""
    if not records:
        return 0.0
    starts = [r[0] for r in records]
    i = max(0, bisect.bisect_right(starts, s + 1e-9) - 1)
    s0, a, b, c, d = records[i]
    x = s - s0
    return a + b * x + c * x * x + d * x ** 3


def geometry_points(g):
    """Points (s, x, y, heading) every ~STEP m along one planView geometry."""
    s0, x0, y0, h0, length = (float(g.get(k)) for k in ("s", "x", "y", "hdg", "length"))
    shape = list(g)[0]
    n = max(2, int(math.ceil(length / STEP)))
    out = []
    if shape.tag in ("line", "arc", "spiral"):
        k0 = float(shape.get("curvature", shape.get("curvStart", "0")))
        k1 = float(shape.get("curvature", shape.get("curvEnd", "0")))
        rate = (k1 - k0) / length if shape.tag == "spiral" else 0.0
        x, y = x0, y0
        sub = 8  # midpoint rule on sub-steps: position by integrating the heading
        for i in range(n + 1):
            u = length * i / n
            out.append((s0 + u, x, y, h0 + k0 * u + 0.5 * rate * u * u))
            if i < n:
                h = length / n / sub
                for j in range(sub):
                    m = u + (j + 0.5) * h
                    th = h0 + k0 * m + 0.5 * rate * m * m
                    x += h * math.cos(th)
                    y += h * math.sin(th)
        return out
    if shape.tag == "poly3":
        a, b, c, d = (float(shape.get(k)) for k in "abcd")
        cu = lambda p: (p, a + b * p + c * p * p + d * p ** 3)
        p_end = None
    else:  # paramPoly3
        au, bu, cu_, du = (float(shape.get(k)) for k in ("aU", "bU", "cU", "dU"))
        av, bv, cv, dv = (float(shape.get(k)) for k in ("aV", "bV", "cV", "dV"))
        cu = lambda p: (au + bu * p + cu_ * p * p + du * p ** 3, av + bv * p + cv * p * p + dv * p ** 3)
        p_end = length if shape.get("pRange", "arcLength") == "arcLength" else 1.0
    # A fine polyline in p. poly3 ends where its arc length reaches the geometry's
    # length; paramPoly3 runs over its whole pRange, its arc length scaled to the
    # geometry's length (pRange fixes the end of the curve, length only the s scale).
    fine, arc = [], 0.0
    p_max = p_end if p_end is not None else 2.0 * length + 10.0
    m = 20 * n
    prev = cu(0.0)
    fine.append((0.0, prev))
    for i in range(1, m + 1):
        p = p_max * i / m
        q = cu(p)
        arc += math.hypot(q[0] - prev[0], q[1] - prev[1])
        fine.append((arc, q))
        prev = q
        if p_end is None and arc >= length:
            break
    ch, sh = math.cos(h0), math.sin(h0)
    scale = 1.0 if p_end is None else arc / length
    arcs = [f[0] for f in fine]
    for i in range(n + 1):
        u = min(length, length * i / n) * scale
        j = min(len(fine) - 1, max(1, bisect.bisect_left(arcs, u)))
        (a0, q0), (a1, q1) = fine[j - 1], fine[j]
        w = 0.0 if a1 == a0 else (u - a0) / (a1 - a0)
        lu, lv = q0[0] + w * (q1[0] - q0[0]), q0[1] + w * (q1[1] - q0[1])
        out.append((s0 + u / scale, x0 + ch * lu - sh * lv, y0 + sh * lu + ch * lv,
                    h0 + math.atan2(q1[1] - q0[1], q1[0] - q0[0])))
    return out


class Road:
    def __init__(self, node):
        self.id = node.get("id")
        self.length = float(node.get("length"))
        self.points = []
        for g in sorted(node.find("planView"), key=lambda g: float(g.get("s"))):
            self.points.extend(geometry_points(g))
        self.points.sort(key=lambda p: p[0])
        self.ss = [p[0] for p in self.points]
        lanes = node.find("lanes")
        self.offset = sorted(poly(o, "s") for o in lanes.findall("laneOffset"))
        self.sections = []
        for sec in lanes.findall("laneSection"):
            s0 = float(sec.get("s"))
            lanes_by_id = {}
            for side in ("left", "right"):
                for lane in sec.findall(side + "/lane"):
                    lid = int(lane.get("id"))
                    if lid in lanes_by_id:
                        continue
                    widths = sorted((s0 + r[0],) + r[1:] for r in (poly(w, "sOffset") for w in lane.findall("width")))
                    borders = sorted((s0 + r[0],) + r[1:] for r in (poly(w, "sOffset") for w in lane.findall("border")))
                    links = {k: int(n.get("id")) for k in ("predecessor", "successor")
                             for n in lane.findall("link/" + k)}
                    lanes_by_id[lid] = (lane.get("type"), widths, borders, links)
            self.sections.append((s0, lanes_by_id))
        self.sections.sort(key=lambda t: t[0])

    def section_index(self, s):
        starts = [t[0] for t in self.sections]
        return max(0, bisect.bisect_right(starts, s + 1e-9) - 1)

    def lane_ids(self, lane_id):
        """The lane's id in each section, followed through its lane links in the direction
        of travel (right lanes along s, left lanes against it); same id without a link."""
        order = range(len(self.sections)) if lane_id < 0 else range(len(self.sections) - 1, -1, -1)
        ids, lid = {}, lane_id
        for k in order:
            ids[k] = lid
            lane = self.sections[k][1].get(lid)
            if lane:
                lid = lane[3].get("successor" if lane_id < 0 else "predecessor", lid)
        return ids

    def centre_t(self, ids, s):
        k = self.section_index(s)
        _, lanes = self.sections[k]
        lane_id = ids[k]
        side = 1 if lane_id > 0 else -1
        inner = outer = cubic_at(self.offset, s)
        for lid in range(side, lane_id + side, side):
            inner = outer
            if lid in lanes:
                _, widths, borders, _ = lanes[lid]
                if widths:
                    outer = inner + side * cubic_at(widths, s)
                elif borders:
                    outer = cubic_at(borders, s)
        return 0.5 * (inner + outer)

    def centre_line(self, lane_id):
        line, ids = [], self.lane_ids(lane_id)
        for s, x, y, h in self.points:
            t = self.centre_t(ids, min(s, self.length))
            line.append((x - t * math.sin(h), y + t * math.cos(h)))
        return line


def distance_to_polyline(p, line, hint):
    """Distance from p to the polyline near index hint (searched both ways)."""
    best, best_i = float("inf"), hint
    lo, hi = max(0, hint - 400), min(len(line) - 1, hint + 400)
    for i in range(lo, hi):
        (ax, ay), (bx, by) = line[i], line[i + 1]
        dx, dy = bx - ax, by - ay
        L2 = dx * dx + dy * dy
        w = 0.0 if L2 == 0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / L2))
        d = math.hypot(p[0] - ax - w * dx, p[1] - ay - w * dy)
        if d < best:
            best, best_i = d, i
    return best, best_i


def nearest_index(p, line):
    return min(range(0, len(line), 20), key=lambda i: (line[i][0] - p[0]) ** 2 + (line[i][1] - p[1]) ** 2)


def survey(path, report_lanes):
    root = ET.parse(path).getroot()
    counts = {"lanes": 0, "loaded": 0, "within": 0, "smoothed": 0, "worst": 0.0}
    for rn in root.findall("road"):
        road = Road(rn)
        # Every driving lane where a route along it starts: right lanes in the first
        # section, left lanes (driven against s) in the last.
        first, last = road.sections[0][1], road.sections[-1][1]
        ids = sorted([lid for lid, lane in first.items() if lid < 0 and lane[0] == "driving"] +
                     [lid for lid, lane in last.items() if lid > 0 and lane[0] == "driving"])
        for lid in ids:
            counts["lanes"] += 1
            try:
                sc = calmride.load_scenario(path, road=[road.id], lane=lid)
                route = sc.route()
            except Exception as e:  # calmride.InputError: the reason is the survey's output
                if report_lanes:
                    print(f"  refused road {road.id} lane {lid}: {e}")
                continue
            counts["loaded"] += 1
            if "steps smoothed" in sc.description:
                counts["smoothed"] += 1
            line = road.centre_line(lid)
            xs, ys = route.x, route.y
            hint = nearest_index((xs[0], ys[0]), line)
            worst = 0.0
            for x, y in zip(xs, ys):
                d, hint = distance_to_polyline((x, y), line, hint)
                worst = max(worst, d)
            counts["worst"] = max(counts["worst"], worst)
            if worst <= TOLERANCE:
                counts["within"] += 1
            elif report_lanes:
                note = " (a smoothed step)" if "steps smoothed" in sc.description else ""
                print(f"  road {road.id} lane {lid}: {worst:.4f} m from the reference{note}")
    return counts


def line(name, c):
    return (f"{name}: {c['lanes']} driving lanes, {c['loaded']} load, {c['within']} within "
            f"{TOLERANCE * 100:.0f} cm (worst {c['worst'] * 1000:.2f} mm), {c['smoothed']} with a smoothed step")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+")
    parser.add_argument("--lanes", action="store_true", help="list refusals and lanes beyond the tolerance")
    args = parser.parse_args()
    total = {"lanes": 0, "loaded": 0, "within": 0, "smoothed": 0, "worst": 0.0}
    for path in args.files:
        if args.lanes:
            print(path)
        c = survey(path, args.lanes)
        for k in total:
            total[k] = max(total[k], c[k]) if k == "worst" else total[k] + c[k]
        print(line(path, c))
    print(line("total", total))
    return 0


if __name__ == "__main__":
    sys.exit(main())
