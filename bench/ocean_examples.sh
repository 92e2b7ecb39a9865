#!/usr/bin/env bash
# The ocean examples at full length, outputs off: the probe error against the procedural surface
# (summary.json probe_error) relative to the RMS wave height the probes see (probes.csv
# reference_height about its mean). Usage: bench/ocean_examples.sh BUILD_DIR [EXAMPLE.json ...]
set -euo pipefail
build=${1:?usage: bench/ocean_examples.sh BUILD_DIR [EXAMPLE.json ...]}
shift
src=$(cd "$(dirname "$0")/.." && pwd)
examples=("$@")
[ ${#examples[@]} -eq 0 ] && examples=("$src"/examples/stokes_swell_window.json "$src"/examples/moving_window_swell.json
  "$src"/examples/fig9b_failure_modes/*.json "$src"/examples/deep_water_window.json "$src"/examples/deep_water_jonswap_window.json
  "$src"/examples/tiled_ocean_window.json)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf "%-40s %8s %10s %10s %10s %8s\n" example frames rms_m max_m wave_rms_m rms/wave
for scene in "${examples[@]}"; do
  name=$(basename "$(dirname "$scene")")/$(basename "$scene" .json)
  /usr/bin/python3 - "$scene" "$work/scene.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j["output"] = {"particles": {"vdb": False}, "surface": {"vdb": False, "obj": False}, "fabs": {"vdb": False},
               "preview": {"enabled": False}}
json.dump(j, open(sys.argv[2], "w"))
PY
  "$build/fabsim" run "$work/scene.json" --out "$work/out" --overwrite -q > /dev/null 2>&1
  /usr/bin/python3 - "$work/out" "$name" <<'PY'
import csv, json, math, sys
out, name = sys.argv[1], sys.argv[2]
s = json.load(open(out + "/summary.json"))
ref = [float(r["reference_height"]) + float(r["z"]) for r in csv.DictReader(open(out + "/probes.csv"))]
mean = sum(ref) / len(ref)
wave = math.sqrt(sum((h - mean) ** 2 for h in ref) / len(ref))
e = s["probe_error"]
print("%-40s %8d %10.4g %10.4g %10.4g %7.1f%%" % (name, s["frames_written"], e["rms"], e["max"], wave, 100 * e["rms"] / wave))
PY
done
