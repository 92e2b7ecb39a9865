#!/usr/bin/env bash
# Issue #9's "cost follows the liquid" figure: the lake window (examples/lake_moving_window.json,
# 24 frames, every output off) in its own domain (6 x 1.5 x 1 m, 96 x 24 x 16 cells: "x1") and
# in a domain doubled in x and y (12 x 3 x 1 m, 192 x 48 x 16 cells: "x4"), the same window,
# particles and substeps. Rounds alternate the scenes (the machine is shared); each prints the
# wall time per substep over frames 4-24 and its stages, and the round's x4 / x1.
#
# In "x4" the lake covers the larger domain as the example's lake covers its own. "x4_lake_end"
# keeps the example's 20 m lake box, whose end then lies inside the larger domain (x = 11 m at
# t = 0, 12 m at t = 1 s): the figure earlier stops measured, with a FAB face the x1 scene does
# not have (its seeding tiles and band blocks are not a plane's).
# Usage: bench/lake_domain_scaling.sh [build/fabsim] [rounds] [threads]
set -euo pipefail
bin=${1:-build/fabsim}
rounds=${2:-3}
threads=${3:-2}
scene=$(dirname "$0")/../examples/lake_moving_window.json
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 - "$scene" "$work" <<'PY'
import copy, json, sys
base = json.load(open(sys.argv[1]))
base["time"]["frames"] = 24
base["output"] = {"checkpoint_every": 0, "particles": {"vdb": False}, "surface": {"vdb": False, "obj": False},
                  "fabs": {"vdb": False}, "preview": {"enabled": False}}
def lake_box(s):  # the lake: (box & half-space) - window
    return s["fabs"][0]["shape"]["shapes"][0]["shapes"][0]
json.dump(base, open(sys.argv[2] + "/x1.json", "w"))
end = copy.deepcopy(base)
end["domain"]["max"] = [12, 3, 1]
end["kill_box"]["max"] = [12.5, 3.5, 2]
json.dump(end, open(sys.argv[2] + "/x4_lake_end.json", "w"))
big = copy.deepcopy(end)
lake_box(big)["min"] = [-100, -100, -10]
lake_box(big)["max"] = [100, 100, 10]
json.dump(big, open(sys.argv[2] + "/x4.json", "w"))
PY
per_step() { # scene -> "ms_per_step stage=ms ..."
  "$bin" run "$work/$1.json" --out "$work/out-$1" --overwrite -q -j "$threads" > "$work/log" 2>&1 || { cat "$work/log" >&2; exit 1; }
  python3 - "$work/out-$1/stats.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])][4:]
steps = sum(r["substeps"] for r in rows)
stages = {}
for r in rows:
    for k, v in r["stage_seconds"].items():
        stages[k] = stages.get(k, 0.0) + v
top = sorted(((v, k) for k, v in stages.items() if v > 0), reverse=True)[:8]
print(f"{1e3 * sum(r['wall_seconds'] for r in rows) / steps:.2f}", " ".join(f"{k}={1e3 * v / steps:.2f}" for v, k in top))
PY
}
for r in $(seq 1 "$rounds"); do
  line1=$(per_step x1); line4=$(per_step x4); lineE=$(per_step x4_lake_end)
  t1=${line1%% *}; t4=${line4%% *}; tE=${lineE%% *}
  echo "round $r: x1 $t1 ms/substep, x4 $t4 (x4 / x1 = $(python3 -c "print(f'{$t4 / $t1:.3f}')")), x4_lake_end $tE ($(python3 -c "print(f'{$tE / $t1:.3f}')"))"
  echo "  x1: ${line1#* }"
  echo "  x4: ${line4#* }"
  echo "  x4_lake_end: ${lineE#* }"
done
