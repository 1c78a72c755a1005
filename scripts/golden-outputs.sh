#!/usr/bin/env bash
# Golden outputs: the files a fixed set of commands writes (plan, track, drive, sweep,
# trajectory, route, render frames), with the wall-clock fields removed, so that a
# change meant to keep behaviour can show it did: byte-identical before and after.
#
#   scripts/golden-outputs.sh run BIN DIR     run the commands with BIN, normalised outputs into DIR
#   scripts/golden-outputs.sh compare [REV]   build REV (default HEAD) in a scratch worktree and the
#                                             working tree in build/, run both, list every file that differs
#
# Wall-clock fields dropped: JSON keys and CSV columns named solve_time_s, step_solve_ms,
# realtime_margin, latency*, solve_ms*, wall_time*; the output directory's path reads <out>.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

normalise() {  # every JSON and CSV file under $1, in place
  /usr/bin/python3 - "$1" <<'EOF'
import csv, io, json, os, re, sys
clock = re.compile(r"^(solve_time_s|step_solve_ms|realtime_margin|latency.*|solve_ms.*|wall_time.*)$")
root_dir = os.path.realpath(sys.argv[1])
def strip(v):  # the clock's fields out, the output directory's path as <out>
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if not clock.match(k)}
    if isinstance(v, list):
        return [strip(x) for x in v]
    if isinstance(v, str):
        return v.replace(root_dir, "<out>")
    return v
for base, _, files in os.walk(sys.argv[1]):
    for name in files:
        path = os.path.join(base, name)
        if name.endswith(".json"):
            with open(path) as f:
                data = strip(json.load(f))
            with open(path, "w") as f:
                json.dump(data, f, indent=1, sort_keys=True)
        elif name.endswith(".csv"):
            with open(path, newline="") as f:
                rows = list(csv.reader(f))
            if not rows:
                continue
            keep = [i for i, h in enumerate(rows[0]) if not clock.match(h)]
            out = io.StringIO()
            csv.writer(out, lineterminator="\n").writerows(
                [[r[i].replace(root_dir, "<out>") for i in keep if i < len(r)] for r in rows])
            with open(path, "w") as f:
                f.write(out.getvalue())
EOF
}

run_set() {  # $1 the calmride binary, $2 the output directory
  local bin=$1 out=$2 data=$root/tests/data/commonroad
  rm -rf "$out" && mkdir -p "$out"
  local q=(-q)
  "$bin" "${q[@]}" route --scenario a12-exit --out "$out/route" >/dev/null
  "$bin" "${q[@]}" plan --scenario a12-exit --objective ms --target-time 69 --out "$out/ms69" >/dev/null
  "$bin" "${q[@]}" plan --scenario a12-exit --objective ma --weight 5 --solver ipopt --out "$out/ma5" >/dev/null
  "$bin" "${q[@]}" plan --scenario s-bend --mode rh --objective ms --weight 4 --out "$out/rh" >/dev/null
  for c in stanley pure-pursuit lqr mpc; do
    "$bin" "${q[@]}" track --plan "$out/ms69" --controller "$c" --out "$out/track-$c" >/dev/null || true
  done
  "$bin" "${q[@]}" track --plan "$out/ma5" --model raycast --out "$out/track-raycast" >/dev/null || true
  "$bin" "${q[@]}" drive --scenario s-bend --weight 4 --out "$out/drive" >/dev/null || true
  "$bin" "${q[@]}" plan --scenario exit-ramp --objective ms --weight 5 --out "$out/exit-ramp" >/dev/null
  "$bin" "${q[@]}" track --plan "$out/exit-ramp" --out "$out/track-exit-ramp" >/dev/null || true
  "$bin" "${q[@]}" track --trajectory "$root/examples/trajectories/a12-exit-ma62.csv" --scenario a12-exit \
    --out "$out/trajectory-csv" >/dev/null || true
  "$bin" "${q[@]}" track --trajectory "$data/solution_KS2_SM1_DEU_Guetersloh-36_1_T-1_2020a.xml" \
    --scenario "$data/DEU_Guetersloh-36_1_T-1.xml" --out "$out/trajectory-world" >/dev/null || true
  "$bin" "${q[@]}" plan --scenario "$data/DEU_A9-3_1_T-1.xml" --objective ma --weight 1 --out "$out/a9" >/dev/null
  cat >"$out/sweep.json" <<EOF2
{"scenarios": ["s-bend"], "objectives": ["ms", "ma"], "weights": [2, 8], "track": {"controllers": ["stanley"]}}
EOF2
  "$bin" "${q[@]}" sweep --config "$out/sweep.json" --jobs 1 --out "$out/sweep" >/dev/null || true
  "$bin" "${q[@]}" render --run "$out/track-stanley" --frames-dir "$out/frames" --start 30 --end 30.1 \
    --width 320 --height 180 --camera chase >/dev/null
  "$bin" "${q[@]}" render --run "$out/trajectory-world" --frames-dir "$out/frames-world" --start 1 --end 1.1 \
    --width 320 --height 180 --camera top >/dev/null
  rm -f "$out/sweep.json"
  find "$out" -name '*.mp4' -delete
  normalise "$out"
}

case "${1:-}" in
  run)
    mkdir -p "$3"
    run_set "$(realpath "$2")" "$(realpath "$3")"
    ;;
  compare)
    rev=${2:-HEAD}
    scratch=$(mktemp -d)
    trap 'git -C "$root" worktree remove --force "$scratch/base" >/dev/null 2>&1 || true; rm -rf "$scratch"' EXIT
    git worktree add --detach "$scratch/base" "$rev" >/dev/null
    (cd "$scratch/base" && cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCALMRIDE_PYTHON=OFF >/dev/null &&
      cmake --build build -j"${CALMRIDE_JOBS:-2}" --target calmride >/dev/null)
    cmake --build build -j"${CALMRIDE_JOBS:-2}" --target calmride >/dev/null
    run_set "$scratch/base/build/calmride" "$scratch/before"
    run_set "$root/build/calmride" "$scratch/after"
    if diff -rq "$scratch/before" "$scratch/after"; then
      echo "golden-outputs: $(find "$scratch/after" -type f | wc -l) files byte-identical to $rev"
    else
      echo "golden-outputs: the files above differ from $rev" >&2
      exit 1
    fi
    ;;
  *)
    sed -n 2,12p "$0"
    exit 2
    ;;
esac
