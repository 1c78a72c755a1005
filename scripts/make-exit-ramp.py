#!/usr/bin/env python3
"""Writes scenarios/data/exit-ramp.xodr, the built-in OpenDRIVE road: a
motorway whose right lane leaves through a junction onto an exit ramp
(clothoid transitions, a lane narrowing from 3.75 to 3.25 m, a 4 % descent, a
banked right-hand curve of 80 m radius) into a rural road (a left curve, a 3 %
climb, a speed limit in mph). Geometry ends are integrated here
independently of calmride (Simpson's rule, 20 000 intervals per geometry), so
the file's own numbers join to well below a millimetre."""
import math
import sys


def integrate(x, y, hdg, length, k0, k1, n=20000):
    """End pose of a curve whose curvature goes linearly from k0 to k1."""
    rate = (k1 - k0) / length
    h = length / n
    def theta(s):
        return hdg + k0 * s + 0.5 * rate * s * s
    sx = sy = 0.0
    for i in range(n + 1):
        w = 1 if i in (0, n) else (4 if i % 2 else 2)
        t = theta(i * h)
        sx += w * math.cos(t)
        sy += w * math.sin(t)
    return x + sx * h / 3, y + sy * h / 3, theta(length)


def plan_view(x, y, hdg, pieces):
    """pieces: (kind, length, k0, k1). Returns the XML and the end pose."""
    out, s = [], 0.0
    for kind, length, k0, k1 in pieces:
        head = f'      <geometry s="{s:.12g}" x="{x:.12f}" y="{y:.12f}" hdg="{hdg:.15f}" length="{length:.12g}">'
        if kind == "line":
            body = "<line/>"
        elif kind == "arc":
            body = f'<arc curvature="{k0:.15g}"/>'
        else:
            body = f'<spiral curvStart="{k0:.15g}" curvEnd="{k1:.15g}"/>'
        out.append(f"{head}{body}</geometry>")
        x, y, hdg = integrate(x, y, hdg, length, k0, k1)
        s += length
    return "\n".join(out), (x, y, hdg), s


def smoothstep(s0, a, b, length):
    """Cubic from a to b over length with zero end slopes, as OpenDRIVE a b c d."""
    d = b - a
    return f'sOffset="{s0:g}" a="{a:.15g}" b="0" c="{3 * d / length**2:.15g}" d="{-2 * d / length**3:.15g}"'


def road(rid, name, junction, length, plan, lanes, links, extra=""):
    return f"""  <road id="{rid}" name="{name}" length="{length:.12g}" junction="{junction}" rule="RHT">
    <link>{links}</link>
{extra}    <planView>
{plan}
    </planView>
{lanes}
  </road>"""


def lane(lid, kind, width, speed="", link=""):
    return f'          <lane id="{lid}" type="{kind}" level="false">{link}{width}{speed}</lane>'


def w(a, s0=0.0):
    return f'<width sOffset="{s0:g}" a="{a:g}" b="0" c="0" d="0"/>'


def main(path):
    roads = []
    motorway_lanes = lambda: f"""    <lanes>
      <laneSection s="0">
        <left>
{lane(2, "driving", w(3.75))}
{lane(1, "driving", w(3.75))}
        </left>
        <center><lane id="0" type="none" level="false"/></center>
        <right>
{lane(-1, "driving", w(3.75), link='<link><successor id="-1"/></link>')}
{lane(-2, "driving", w(3.75), link='<link><successor id="-2"/></link>')}
{lane(-3, "shoulder", w(2.5))}
        </right>
      </laneSection>
    </lanes>"""
    speed100 = '    <type s="0" type="motorway"><speed max="100" unit="km/h"/></type>\n'

    plan1, end1, len1 = plan_view(0.0, 0.0, 0.0, [("line", 200.0, 0, 0)])
    roads.append(road("1", "motorway", "-1", len1, plan1, motorway_lanes(),
                      '<successor elementType="junction" elementId="100"/>', speed100))

    # Junction 100: the motorway continues (road 10) and its right lane exits (road 11).
    plan10, end10, len10 = plan_view(*end1, [("line", 60.0, 0, 0)])
    lanes10 = f"""    <lanes>
      <laneSection s="0">
        <center><lane id="0" type="none" level="false"/></center>
        <right>
{lane(-1, "driving", w(3.75), link='<link><predecessor id="-1"/><successor id="-1"/></link>')}
{lane(-2, "driving", w(3.75), link='<link><predecessor id="-2"/><successor id="-2"/></link>')}
        </right>
      </laneSection>
    </lanes>"""
    roads.append(road("10", "motorway through", "100", len10, plan10, lanes10,
                      '<predecessor elementType="road" elementId="1" contactPoint="end"/>'
                      '<successor elementType="road" elementId="3" contactPoint="start"/>', speed100))
    plan3, _, len3 = plan_view(*end10, [("line", 200.0, 0, 0)])
    roads.append(road("3", "motorway", "-1", len3, plan3, motorway_lanes(),
                      '<predecessor elementType="junction" elementId="100"/>', speed100))

    # The exit connector: reference line from the motorway's end, its lane
    # shifted right by one lane (laneOffset), curving into the ramp.
    plan11, end11, len11 = plan_view(*end1, [("spiral", 60.0, 0.0, -1 / 200)])
    lanes11 = f"""    <lanes>
      <laneOffset s="0" a="-3.75" b="0" c="0" d="0"/>
      <laneSection s="0">
        <center><lane id="0" type="none" level="false"/></center>
        <right>
{lane(-1, "driving", w(3.75), link='<link><predecessor id="-2"/><successor id="-1"/></link>')}
        </right>
      </laneSection>
    </lanes>"""
    roads.append(road("11", "exit connector", "100", len11, plan11, lanes11,
                      '<predecessor elementType="road" elementId="1" contactPoint="end"/>'
                      '<successor elementType="road" elementId="4" contactPoint="start"/>',
                      '    <type s="0" type="motorway"><speed max="80" unit="km/h"/></type>\n'))

    # The ramp: clothoids into a banked 80 m right curve, narrowing, descending.
    plan4, end4, len4 = plan_view(*end11, [("arc", 40.0, -1 / 200, -1 / 200), ("spiral", 50.0, -1 / 200, -1 / 80),
                                           ("arc", 60.0, -1 / 80, -1 / 80), ("spiral", 50.0, -1 / 80, 0.0),
                                           ("line", 60.0, 0, 0)])
    g = 0.04  # descent
    elevation4 = f"""    <elevationProfile>
      <elevation s="0" a="0" b="0" c="{-g / 80:.15g}" d="0"/>
      <elevation s="40" a="{-g * 20:.15g}" b="{-g:.15g}" c="0" d="0"/>
      <elevation s="180" a="{-g * 20 - g * 140:.15g}" b="{-g:.15g}" c="{g / 80:.15g}" d="0"/>
      <elevation s="220" a="{-g * 20 - g * 140 - g * 20:.15g}" b="0" c="0" d="0"/>
    </elevationProfile>
    <lateralProfile>
      <superelevation s="0" a="0" b="0" c="0" d="0"/>
      <superelevation {smoothstep(40, 0.0, 0.06, 50).replace('sOffset', 's')}/>
      <superelevation s="90" a="0.06" b="0" c="0" d="0"/>
      <superelevation {smoothstep(150, 0.06, 0.0, 50).replace('sOffset', 's')}/>
      <superelevation s="200" a="0" b="0" c="0" d="0"/>
    </lateralProfile>
"""
    lanes4 = f"""    <lanes>
      <laneOffset s="0" a="-3.75" b="0" c="0" d="0"/>
      <laneSection s="0">
        <center><lane id="0" type="none" level="false"/></center>
        <right>
{lane(-1, "driving", f'<width {smoothstep(0, 3.75, 3.25, 40)}/><width sOffset="40" a="3.25" b="0" c="0" d="0"/>',
      '<speed sOffset="0" max="80" unit="km/h"/><speed sOffset="90" max="60" unit="km/h"/>',
      '<link><predecessor id="-1"/><successor id="-1"/></link>')}
{lane(-2, "shoulder", w(2.0))}
        </right>
      </laneSection>
    </lanes>"""
    roads.append(road("4", "exit ramp", "-1", len4, plan4, lanes4,
                      '<predecessor elementType="junction" elementId="100"/>'
                      '<successor elementType="road" elementId="5" contactPoint="start"/>', elevation4))

    # The rural road: its reference line at the ramp lane's left edge, a left
    # curve between clothoids, a 3 % climb, 45 mph.
    x4, y4, h4 = end4
    start5 = (x4 + 3.75 * math.sin(h4), y4 - 3.75 * math.cos(h4), h4)
    plan5, _, len5 = plan_view(*start5, [("line", 40.0, 0, 0), ("spiral", 40.0, 0.0, 1 / 120), ("arc", 50.0, 1 / 120, 1 / 120),
                                         ("spiral", 40.0, 1 / 120, 0.0), ("line", 80.0, 0, 0)])
    z0, c = -g * 180, 0.03
    elevation5 = f"""    <elevationProfile>
      <elevation s="0" a="{z0:.15g}" b="0" c="{c / 60:.15g}" d="0"/>
      <elevation s="30" a="{z0 + c * 15:.15g}" b="{c:.15g}" c="0" d="0"/>
      <elevation s="200" a="{z0 + c * 15 + c * 170:.15g}" b="{c:.15g}" c="{-c / 60:.15g}" d="0"/>
      <elevation s="230" a="{z0 + c * 15 + c * 170 + c * 15:.15g}" b="0" c="0" d="0"/>
    </elevationProfile>
"""
    lanes5 = f"""    <lanes>
      <laneSection s="0">
        <left>
{lane(1, "driving", w(3.25))}
        </left>
        <center><lane id="0" type="none" level="false"/></center>
        <right>
{lane(-1, "driving", w(3.25), link='<link><predecessor id="-1"/></link>')}
{lane(-2, "border", w(0.5))}
        </right>
      </laneSection>
    </lanes>"""
    roads.append(road("5", "rural road", "-1", len5, plan5, lanes5,
                      '<predecessor elementType="road" elementId="4" contactPoint="end"/>',
                      '    <type s="0" type="rural"><speed max="45" unit="mph"/></type>\n' + elevation5))

    junction = """  <junction id="100" name="exit">
    <connection id="0" incomingRoad="1" connectingRoad="10" contactPoint="start">
      <laneLink from="-1" to="-1"/>
      <laneLink from="-2" to="-2"/>
    </connection>
    <connection id="1" incomingRoad="1" connectingRoad="11" contactPoint="start">
      <laneLink from="-2" to="-1"/>
    </connection>
  </junction>"""
    text = f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated by scripts/make-exit-ramp.py; calmride's built-in OpenDRIVE road. -->
<OpenDRIVE>
  <header revMajor="1" revMinor="6" name="calmride exit ramp" version="1" date="2026-12-13"/>
{chr(10).join(roads)}
{junction}
</OpenDRIVE>
"""
    with open(path, "w") as f:
        f.write(text)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "scenarios/data/exit-ramp.xodr")
