#!/usr/bin/env python3
"""The lane-centre example planner, misbehaving on request (tests of calmride drive --planner-cmd).

  --malformed 3,7      answer these requests (seq) with broken JSON
  --wrong-schema 4     answer these with a station lacking "v"
  --late 5,6 --sleep S answer these only after S seconds
  --crash-at 20        exit with code 3 on this request
  --flood-at 9         from this request on, write junk lines without end
  --never-ready        never answer start
  --creep-at S         plans that brake to a crawl (0.06 m/s) at station S (m) and keep it
  --no-seq             answer without echoing seq
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "examples", "planners"))
import lane_centre  # noqa: E402


def seqs(text):
    return {int(x) for x in text.split(",") if x}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--malformed", type=seqs, default=set())
    p.add_argument("--wrong-schema", type=seqs, default=set())
    p.add_argument("--late", type=seqs, default=set())
    p.add_argument("--sleep", type=float, default=0.5)
    p.add_argument("--crash-at", type=int, default=0)
    p.add_argument("--flood-at", type=int, default=0)
    p.add_argument("--never-ready", action="store_true")
    p.add_argument("--creep-at", type=float, default=None)
    p.add_argument("--no-seq", action="store_true")
    a = p.parse_args()
    for line in sys.stdin:
        message = json.loads(line)
        if message["type"] == "start":
            if a.never_ready:
                time.sleep(3600)
            print(json.dumps({"type": "ready", "protocol": 1}), flush=True)
            continue
        if message["type"] == "end":
            return
        seq = message["seq"]
        if seq == a.crash_at:
            print("misbehaving planner: crashing on request %d" % seq, file=sys.stderr)
            sys.exit(3)
        if a.flood_at and seq >= a.flood_at:
            junk = "flood " * 20 + "\n"
            while True:
                sys.stdout.write(junk)
        answer = lane_centre.plan(message)
        if a.creep_at is not None:
            for st in answer["stations"]:
                st["v"] = max(0.06, min(st["v"], max(0.0, 2 * 1.5 * (a.creep_at - st["s"])) ** 0.5))
        if a.no_seq:
            del answer["seq"]
        if seq in a.late:
            time.sleep(a.sleep)
        if seq in a.malformed:
            print('{"type": "plan", "stations": [{"s": 1,', flush=True)
        elif seq in a.wrong_schema:
            del answer["stations"][1]["v"]
            print(json.dumps(answer), flush=True)
        else:
            print(json.dumps(answer), flush=True)


if __name__ == "__main__":
    main()
