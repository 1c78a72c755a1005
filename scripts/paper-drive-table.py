#!/usr/bin/env python3
"""The markdown table of docs/RESULTS.md's closed-loop Table I from a sweep of
app/studies/paper-drive.json: python3 scripts/paper-drive-table.py DIR/results.csv"""
import csv
import sys

rows = list(csv.DictReader(open(sys.argv[1])))
key = lambda r: (r["objective"], float(r["tp"]), float(r["ts"]), r["solver"])
open_loop = {key(r): r for r in rows if r["mode"] == "rh"}
drives = {key(r): r for r in rows if r["mode"] == "drive"}
print("| obj | Tp | Ts | T open (s) | T loop (s) | D open | D loop planned | D loop achieved | kept | misses Ipopt | misses calmride | p99 ms Ipopt | p99 ms calmride | verdict |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for k in sorted(drives):
    objective, tp, ts, solver = k
    if solver != "ipopt":
        continue
    o, d, c = open_loop[k], drives[k], drives[(objective, tp, ts, "calmride")]
    col = "d_ms" if objective == "ms" else "d_ma"
    d_open, d_loop, d_achieved = float(o[col]), float(d[col]), float(d["achieved_" + col])
    replans = int(d["replans"])
    print(f"| {objective} | {tp:g} | {ts:g} | {float(o['travel_time_s']):.2f} | {float(d['travel_time_s']):.2f} | {d_open:.1f} | {d_loop:.1f} | "
          f"{d_achieved:.1f} | {100 * d_open / d_achieved:.0f}% | {d['deadline_misses']}/{replans} | {c['deadline_misses']}/{c['replans']} | "
          f"{float(d['latency_p99_ms']):.1f} | {float(c['latency_p99_ms']):.1f} | {d['verdict']} |")
