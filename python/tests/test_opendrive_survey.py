"""scripts/opendrive_survey.py's independent lane-centre evaluation against calmride's
OpenDRIVE import, on a file with every geometry kind, a laneOffset cubic, a width cubic,
lane links that renumber a lane and a lane driven against s."""
import importlib.util
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SPEC = importlib.util.spec_from_file_location("opendrive_survey", ROOT / "scripts" / "opendrive_survey.py")
survey = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(survey)


def width(a, c=0.0, d=0.0, s=0.0):
    return f'<width sOffset="{s}" a="{a}" b="0" c="{c}" d="{d}"/>'


def test_every_lane_of_a_mixed_road_lies_on_the_independent_lane_centre(tmp_path):
    plan = (
        '<geometry s="0" x="0" y="0" hdg="0" length="40"><line/></geometry>'
        '<geometry s="40" x="40" y="0" hdg="0" length="30"><spiral curvStart="0" curvEnd="0.02"/></geometry>'
    )
    # The spiral's end, integrated here, starts the arc and the cubic after it.
    x, y, n = 40.0, 0.0, 30000
    for i in range(n):
        m = (i + 0.5) * 30.0 / n
        th = 0.02 * m * m / 60.0
        x += 30.0 / n * math.cos(th)
        y += 30.0 / n * math.sin(th)
    h = 0.02 * 30.0 / 2.0
    plan += f'<geometry s="70" x="{x!r}" y="{y!r}" hdg="{h!r}" length="20"><arc curvature="0.02"/></geometry>'
    h2 = h + 0.4
    x2 = x + (math.sin(h2) - math.sin(h)) / 0.02
    y2 = y - (math.cos(h2) - math.cos(h)) / 0.02
    plan += (f'<geometry s="90" x="{x2!r}" y="{y2!r}" hdg="{h2!r}" length="40">'
             '<paramPoly3 aU="0" bU="40" cU="0" dU="0" aV="0" bV="0" cV="-3" dV="1" pRange="normalized"/></geometry>')
    # laneOffset: a smooth 0 -> 0.4 m cubic over s = 20-60; lane -1 widens 3.5 -> 4 m
    # over the first section and continues as lane -2 beside a zero-width shoulder.
    lanes = (
        '<laneOffset s="0" a="0" b="0" c="0" d="0"/><laneOffset s="20" a="0" b="0" c="0.00075" d="-0.0000125"/>'
        '<laneOffset s="60" a="0.4" b="0" c="0" d="0"/>'
        '<laneSection s="0"><left><lane id="1" type="driving"><link><predecessor id="1"/></link>'
        + width(3.5) + '</lane></left><center><lane id="0" type="none"/></center><right>'
        '<lane id="-1" type="driving"><link><successor id="-2"/></link>'
        + width(3.5, 3 * 0.5 / 65 ** 2, -2 * 0.5 / 65 ** 3) + '</lane></right></laneSection>'
        '<laneSection s="65"><left><lane id="1" type="driving"><link><predecessor id="1"/></link>' + width(3.5) +
        '</lane></left><center><lane id="0" type="none"/></center><right>'
        '<lane id="-1" type="shoulder">' + width(0.0) + '</lane>'
        '<lane id="-2" type="driving"><link><predecessor id="-1"/></link>' + width(4.0) + '</lane>'
        '</right></laneSection>'
    )
    xml = (f'<?xml version="1.0"?><OpenDRIVE><header revMajor="1" revMinor="6"/>'
           f'<road id="1" length="130" junction="-1"><link/><planView>{plan}</planView><lanes>{lanes}</lanes></road>'
           '</OpenDRIVE>')
    path = tmp_path / "mixed.xodr"
    path.write_text(xml)
    counts = survey.survey(str(path), report_lanes=True)
    assert counts["lanes"] == 2
    assert counts["loaded"] == 2 and counts["within"] == 2, counts
    assert counts["worst"] < 2e-3, counts
