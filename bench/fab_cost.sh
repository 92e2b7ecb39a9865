#!/usr/bin/env bash
# The FABs' cost per step (issue #7): runs each scene with every output off for N frames and
# prints, per substep, the wall time, the simulation stages that do not touch FABs, and the rest:
# the FAB cost (fab_shapes, fab_bands, fab_surface, fab_damping, material_set, boundary and what no stage
# timer covers: the per-frame surface update for outputs and probes, the CFL bound, the frame
# loop), over frames 1..N (not the set-up). The formula does not depend on which stages a build
# times, so builds compare.
# Usage: bench/fab_cost.sh [build/fabsim] [frames] [scene.json ...]
# Default scenes: the lake window (a FAB over most of the domain, moving) and the deep-water
# wave window (an ocean FAB over most of the domain, every query a Newton inversion).
set -euo pipefail
bin=${1:-build/fabsim}
frames=${2:-12}
shift $(( $# >= 2 ? 2 : $# ))
scenes=("$@")
[ ${#scenes[@]} -eq 0 ] && scenes=(examples/lake_moving_window.json examples/deep_water_window.json)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for scene in "${scenes[@]}"; do
  name=$(basename "$scene" .json)
  python3 - "$scene" "$work/$name.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["output"] = {"particles": {"vdb": False}, "surface": {"vdb": False, "obj": False},
               "fabs": {"vdb": False}, "preview": {"enabled": False}, "checkpoint_every": 0}
json.dump(s, open(sys.argv[2], "w"))
PY
  # Scenes name meshes and VDBs relative to their folder.
  [ -d "$(dirname "$scene")/meshes" ] && ln -sfn "$(cd "$(dirname "$scene")" && pwd)/meshes" "$work/meshes"
  "$bin" run "$work/$name.json" --out "$work/out-$name" --frames "$frames" --overwrite -q > /dev/null
  python3 - "$work/out-$name" "$name" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1] + "/stats.jsonl")][1:]  # frame 0 is the initial state
st = {}
for r in rows:
    for k, v in r["stage_seconds"].items():
        st[k] = st.get(k, 0.0) + v
solver = ["sort", "p2g", "forces", "surface", "projection", "extrapolation", "g2p", "advection",
          "separation", "density", "reseeding"]
steps = sum(r["substeps"] for r in rows)
wall = sum(r["wall_seconds"] for r in rows)
other = sum(st.get(k, 0.0) for k in solver)
fab = {k: round(1e3 * st[k] / steps, 2) for k in ["fab_shapes", "fab_bands", "fab_surface", "fab_damping", "material_set", "boundary"] if k in st}
print(json.dumps({"scene": sys.argv[2], "substeps": steps, "particles": rows[-1]["particles"],
                  "wall_ms_per_step": round(1e3 * wall / steps, 1),
                  "solver_ms_per_step": round(1e3 * other / steps, 1),
                  "fab_ms_per_step": round(1e3 * (wall - other) / steps, 1),
                  "fab_share_percent": round(100 * (wall - other) / wall, 1),
                  "timed_fab_stages_ms": fab}))
PY
done
