#!/usr/bin/env bash
# Checkpoint cost vs frame cost (issue #10): runs a scene (default: the dam break) for N frames
# with a checkpoint after every frame and prints the mean frame wall time (stats.jsonl, outputs
# included), the mean checkpoint write time and size (summary.json), and their ratio.
# Usage: bench/checkpoint_cost.sh [build/fabsim] [scene.json] [frames] [resolution]
set -euo pipefail
bin=${1:-build/fabsim}
scene=${2:-examples/dam_break.json}
frames=${3:-10}
res=${4:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ -n "$res" ]; then
  sed "s/\"resolution\": [0-9]*/\"resolution\": $res/" "$scene" > "$work/scene.json"
else
  cp "$scene" "$work/scene.json"
fi
"$bin" run "$work/scene.json" --out "$work/out" --frames "$frames" -q > /dev/null
python3 - "$work/out" <<'PY'
import json, sys
out = sys.argv[1]
rows = [json.loads(l) for l in open(out + "/stats.jsonl")][1:]
s = json.load(open(out + "/summary.json"))
c = s["checkpoints"]
frame = sum(r["wall_seconds"] for r in rows) / len(rows)
ckpt = c["seconds"] / c["written"]
print(json.dumps({"frames": len(rows), "particles": s["particles"], "frame_s": round(frame, 3),
                  "checkpoint_s": round(ckpt, 4), "checkpoint_MB": round(c["last_bytes"] / 1e6, 1),
                  "ratio_percent": round(100 * ckpt / frame, 2)}))
PY
