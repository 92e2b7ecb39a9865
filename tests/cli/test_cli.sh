#!/usr/bin/env bash
# End-to-end checks of the fabsim command line: flags, bad scenes, and a clean stop on SIGINT.
# Usage: test_cli.sh path/to/fabsim path/to/source
set -u
fabsim=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$fabsim" --version | grep -q "fabsim" || fail "--version"

# Missing --out is a usage error, reported by name.
if "$fabsim" run "$src/examples/dam_break.json" 2> "$work/err"; then fail "run without --out succeeded"; fi
grep -q -- "--out" "$work/err" || fail "missing --out not named: $(cat "$work/err")"

# A bad value is rejected with its JSON path, before any output is created.
cat > "$work/bad.json" <<'JSON'
{"version": 1, "domain": {"min": [0,0,0], "max": [1,1,1], "resolution": 8}, "solver": {"cfl": -1}}
JSON
"$fabsim" run "$work/bad.json" --out "$work/bad_out" 2> "$work/err"
[ $? -eq 2 ] || fail "bad scene exit code"
grep -q "solver.cfl: must be > 0, got -1" "$work/err" || fail "bad scene message: $(cat "$work/err")"
[ ! -e "$work/bad_out" ] || fail "bad scene created its output folder"

# Every command-line mistake exits with 2 and a message naming the flag and the fix.
expect_usage_error() { # expect_usage_error TEXT ARGS...: exit code 2, TEXT in the message
  local text=$1
  shift
  "$fabsim" "$@" > /dev/null 2> "$work/err"
  local code=$?
  [ $code -eq 2 ] || fail "'$*' exit code $code, not 2: $(cat "$work/err")"
  grep -qF -- "$text" "$work/err" || fail "'$*' message lacks '$text': $(cat "$work/err")"
}
expect_usage_error "--out is required: give the folder" run "$src/examples/dam_break.json"
expect_usage_error '--frames: expected a whole number from 0 to 1000000, got "abc"' \
  run "$src/examples/dam_break.json" --out "$work/x" --frames abc
expect_usage_error "--frames: must be from 0 to 1000000, got -3" run "$src/examples/dam_break.json" --out "$work/x" --frames=-3
expect_usage_error "--threads: must be from 1 to 1024, got 0" run "$src/examples/dam_break.json" --out "$work/x" --threads 0
expect_usage_error '--max-memory: expected a memory size such as 8G' run "$src/examples/dam_break.json" --out "$work/x" --max-memory lots
expect_usage_error 'scene: no such file "nope.json"' run nope.json --out "$work/x"
expect_usage_error "--bogus; \`fabsim run --help\` lists the flags" run "$src/examples/dam_break.json" --out "$work/x" --bogus
expect_usage_error "--out needs a value" run "$src/examples/dam_break.json" --out
expect_usage_error "--frames is given more than once; give it once" run "$src/examples/dam_break.json" --out "$work/x" --frames 1 --frames 2
expect_usage_error "--out: is empty; give the folder for the files" run "$src/examples/dam_break.json" --out ""
expect_usage_error "--out: is empty; give the folder for the files" ocean "$src/examples/deep_water_window.json" --out ""
expect_usage_error "give a command: \`fabsim run SCENE --out DIR\`"
expect_usage_error "the scene file is required" validate
[ ! -e "$work/x" ] || fail "a command-line mistake created the output folder"
"$fabsim" --help > /dev/null || fail "--help does not exit 0"

"$fabsim" validate "$src/examples/moving_paddle.json" > "$work/resolved.json" 2> /dev/null || fail "validate"
grep -q '"transfer": "apic"' "$work/resolved.json" || fail "validate output lacks defaults"

# --up-axis takes z or y only, and replaces the scene's output.up_axis (shown by validate).
if "$fabsim" run "$src/examples/dam_break.json" --out "$work/up" --up-axis x 2> "$work/err"; then fail "--up-axis x accepted"; fi
grep -q -- "--up-axis" "$work/err" || fail "bad --up-axis not named: $(cat "$work/err")"
[ ! -e "$work/up" ] || fail "bad --up-axis created its output folder"
"$fabsim" validate "$src/examples/dam_break.json" --up-axis y > "$work/resolved_y.json" 2> /dev/null || fail "validate --up-axis y"
grep -q '"up_axis": "y"' "$work/resolved_y.json" || fail "--up-axis y not in the resolved scene"

# The memory estimate is printed; a scene over the limit is refused at once, before any output.
"$fabsim" validate "$src/examples/dam_break.json" 2>&1 > /dev/null | grep -q "fabsim: memory: about .* MiB (grid" ||
  fail "validate prints no memory estimate"
cat > "$work/huge.json" <<'JSON'
{"version": 1, "domain": {"min": [0,0,0], "max": [1,1,1], "resolution": 1024},
 "liquid": [{"shape": {"type": "box", "min": [0,0,0], "max": [0.4,1,0.6]}}]}
JSON
start=$(date +%s%N)
"$fabsim" run "$work/huge.json" --out "$work/huge" 2> "$work/err"
code=$?
elapsed_ms=$(( ($(date +%s%N) - start) / 1000000 ))
[ $code -eq 2 ] || fail "1024^3 scene exit code $code: $(cat "$work/err")"
grep -q "domain: the run needs about .* TiB (grid .* for 1073741824 cells" "$work/err" || fail "1024^3 message: $(cat "$work/err")"
grep -q "use domain.voxel_size >= " "$work/err" || fail "1024^3 refusal gives no fix: $(cat "$work/err")"
[ "$elapsed_ms" -lt 5000 ] || fail "1024^3 refusal took $elapsed_ms ms"
[ ! -e "$work/huge" ] || fail "a refused scene created its output folder"
"$fabsim" validate "$src/examples/dam_break.json" --max-memory 150M > /dev/null 2> "$work/err"
[ $? -eq 2 ] || fail "--max-memory 150M accepted the 48^3 dam break"
grep -q "more than --max-memory 150M: 150.0 MiB; use domain.voxel_size >= " "$work/err" || fail "--max-memory message: $(cat "$work/err")"
"$fabsim" validate "$src/examples/dam_break.json" --max-memory 2G > /dev/null 2>&1 || fail "--max-memory 2G refused the dam break"

# A scene that simulates nothing is warned about before the run; --strict makes it an error.
cat > "$work/nothing.json" <<'JSON'
{"version": 1, "domain": {"min": [0,0,0], "max": [1,1,1], "resolution": 8}, "time": {"frames": 1},
 "liquid": [{"shape": {"type": "box", "min": [2,2,2], "max": [3,3,3]}},
            {"shape": {"type": "box", "min": [0.1,0.1,0.1], "max": [0.3,0.3,0.3]}}],
 "solids": [{"name": "block", "shape": {"type": "box", "min": [0,0,0], "max": [0.5,0.5,0.5]}}]}
JSON
"$fabsim" run "$work/nothing.json" --out "$work/nothing" -q > /dev/null 2> "$work/err" || fail "a scene with warnings failed"
grep -q "warning: liquid\[0\].shape: lies outside the domain" "$work/err" || fail "no outside-domain warning: $(cat "$work/err")"
grep -q 'warning: liquid\[1\].shape: lies inside solids\[0\] ("block")' "$work/err" || fail "no covered warning: $(cat "$work/err")"
grep -q "warning: the scene simulates nothing" "$work/err" || fail "no simulates-nothing warning: $(cat "$work/err")"
"$fabsim" run "$work/nothing.json" --out "$work/nothing_strict" --strict > /dev/null 2> "$work/err"
[ $? -eq 2 ] || fail "--strict did not refuse a scene with warnings"
grep -q "error: --strict: 3 warning(s) count as errors: " "$work/err" || fail "--strict message: $(cat "$work/err")"
[ ! -e "$work/nothing_strict" ] || fail "--strict refusal created its output folder"
"$fabsim" validate "$src/examples/dam_break.json" --strict > /dev/null 2>&1 || fail "--strict refused the dam break"

# A re-run into a folder with an earlier run's outputs is refused; --overwrite removes exactly
# those (a shorter run leaves no frames of the longer one) and keeps the user's files.
"$fabsim" run "$work/nothing.json" --out "$work/nothing" -q > /dev/null 2> "$work/err"
[ $? -eq 2 ] || fail "a re-run into a used folder was not refused"
grep -q "holds the outputs of an earlier run .*; give another --out, or --overwrite" "$work/err" || fail "re-run message: $(cat "$work/err")"
mkdir -p "$work/mine"
echo "keep me" > "$work/mine/notes.txt"
"$fabsim" run "$work/nothing.json" --out "$work/mine" -q > /dev/null 2> "$work/err"
[ $? -eq 2 ] || fail "a folder with user files was not refused"
grep -q "is not empty (it holds notes.txt)" "$work/err" || fail "user-file message: $(cat "$work/err")"
sed 's/"resolution": 48/"resolution": 12/; s/"frames": 40/"frames": 3/' "$src/examples/dam_break.json" > "$work/short.json"
cp -r "$work/mine" "$work/rerun"
"$fabsim" run "$work/short.json" --out "$work/rerun" --overwrite -q > /dev/null 2>&1 || fail "--overwrite into a user folder"
"$fabsim" run "$work/short.json" --out "$work/rerun" --frames 1 --overwrite -q > /dev/null 2>&1 || fail "--overwrite re-run"
[ -f "$work/rerun/notes.txt" ] || fail "--overwrite removed a user file"
[ -f "$work/rerun/preview/preview.0001.png" ] || fail "--overwrite run wrote no frame 1"
[ ! -e "$work/rerun/preview/preview.0002.png" ] || fail "--overwrite kept a frame of the earlier, longer run"
[ ! -e "$work/rerun/particles/particles.0003.vdb" ] || fail "--overwrite kept particles of the earlier run"
[ "$(wc -l < "$work/rerun/stats.jsonl")" -eq 2 ] || fail "--overwrite stats.jsonl has $(wc -l < "$work/rerun/stats.jsonl") lines"

# scene.resolved.json names every file by its absolute path, so it re-runs from any folder.
"$fabsim" run "$src/examples/moving_paddle.json" --out "$work/paddle" --frames 1 -q > /dev/null 2>&1 || fail "paddle run"
grep -q "\"file\": \"$src/examples/meshes/paddle.obj\"" "$work/paddle/scene.resolved.json" ||
  grep -q '"file": "/' "$work/paddle/scene.resolved.json" || fail "resolved mesh path is not absolute"
mkdir -p "$work/elsewhere"
(cd "$work/elsewhere" && "$fabsim" run ../paddle/scene.resolved.json --out again -q > /dev/null 2> "$work/err") ||
  fail "scene.resolved.json does not re-run from another folder: $(cat "$work/err")"
wait_for_frames() { # wait_for_frames DIR N: until DIR/stats.jsonl lists N frames (60 s at most)
  for _ in $(seq 1 600); do
    [ -f "$1/stats.jsonl" ] && [ "$(wc -l < "$1/stats.jsonl")" -ge "$2" ] && return 0
    sleep 0.1
  done
}
strip_timing() { sed 's/"stage_seconds":{[^}]*}//; s/"wall_seconds":[0-9.e+-]*//' "$1"; }
[ "$(strip_timing "$work/paddle/stats.jsonl")" = "$(strip_timing "$work/elsewhere/again/stats.jsonl")" ] ||
  fail "the re-run from scene.resolved.json differs from the run"

# `fabsim ocean` writes the procedural surface per frame: OBJ (y-up) heights within the wave's
# amplitude and reaching near its crest, a VDB per frame; a second run into the folder is refused
# without --overwrite; a scene without oceans is an input error.
"$fabsim" ocean "$src/examples/stokes_swell_window.json" --out "$work/ocean" --frames 2 -q > /dev/null 2> "$work/err" ||
  fail "fabsim ocean: $(cat "$work/err")"
for n in 0000 0001 0002; do
  [ -s "$work/ocean/ocean/ocean.$n.obj" ] && [ -s "$work/ocean/ocean/ocean.$n.vdb" ] || fail "fabsim ocean frame $n missing"
done
awk '$1 == "v" { y = $3 < 0 ? -$3 : $3; if (y > m) m = y } END { exit !(m > 0.055 && m <= 0.0601) }' \
  "$work/ocean/ocean/ocean.0001.obj" || fail "fabsim ocean: OBJ heights are not the swell's (a = 0.06 m)"
"$fabsim" ocean "$src/examples/stokes_swell_window.json" --out "$work/ocean" --frames 1 -q > /dev/null 2> "$work/err"
[ $? -eq 2 ] && grep -q "add --overwrite to replace them" "$work/err" || fail "fabsim ocean re-run: $(cat "$work/err")"
"$fabsim" ocean "$src/examples/stokes_swell_window.json" --out "$work/ocean" --frames 1 --overwrite -q > /dev/null 2>&1 ||
  fail "fabsim ocean --overwrite"
[ ! -e "$work/ocean/ocean/ocean.0002.obj" ] || fail "fabsim ocean --overwrite kept a frame of the longer run"
# Ctrl-C stops `fabsim ocean` after the frame being written: exit 130, every frame a whole pair.
mkdir -p "$work/ocean_int/ocean"
touch "$work/ocean_int/ocean/.ocean.0007.tmp99999.obj" # a killed run's leftover: removed
"$fabsim" ocean "$src/examples/deep_water_window.json" --out "$work/ocean_int" --frames 2000 -q > "$work/ocean.log" 2>&1 &
pid=$!
for _ in $(seq 1 600); do [ -e "$work/ocean_int/ocean/ocean.0002.vdb" ] && break; sleep 0.1; done
kill -INT $pid
wait $pid
code=$?
[ $code -eq 130 ] || fail "fabsim ocean SIGINT exit code $code ($(cat "$work/ocean.log"))"
grep -q "interrupted" "$work/ocean.log" || fail "fabsim ocean: no interruption note"
objs=$(ls "$work/ocean_int/ocean" | grep -c '^ocean\..*\.obj$')
vdbs=$(ls "$work/ocean_int/ocean" | grep -c '^ocean\..*\.vdb$')
[ "$objs" -ge 3 ] && [ "$objs" -lt 2001 ] && [ "$objs" -eq "$vdbs" ] || fail "fabsim ocean after SIGINT: $objs OBJ, $vdbs VDB"
if ls -A "$work/ocean_int/ocean" | grep -q '^\.'; then fail "fabsim ocean left temporaries: $(ls -A "$work/ocean_int/ocean")"; fi
"$fabsim" ocean "$src/examples/dam_break.json" --out "$work/noocean" -q > /dev/null 2> "$work/err"
[ $? -eq 2 ] && grep -q 'has no "oceans"' "$work/err" || fail "fabsim ocean without oceans: $(cat "$work/err")"

# `fabsim preview` draws a run's previews again from its written frames (here a mesh paddle):
# every complete frame by default, the same image as the run's own re-rendered the same way,
# another image for another camera, one frame with --frames; mistakes exit with 2.
"$fabsim" preview "$work/paddle" --out-dir "$work/pv_auto" -q > "$work/pv.log" 2> "$work/err" || fail "fabsim preview: $(cat "$work/err")"
[ -s "$work/pv_auto/preview.0000.png" ] && [ -s "$work/pv_auto/preview.0001.png" ] || fail "fabsim preview wrote no PNGs"
grep -q "2 preview(s), frames 0 to 1" "$work/pv.log" || fail "fabsim preview summary: $(cat "$work/pv.log")"
"$fabsim" preview "$work/paddle" --frames 1 --out-dir "$work/pv_again" -q > /dev/null 2>&1 || fail "fabsim preview --frames 1"
[ ! -e "$work/pv_again/preview.0000.png" ] || fail "fabsim preview --frames 1 drew frame 0"
cmp -s "$work/pv_auto/preview.0001.png" "$work/pv_again/preview.0001.png" || fail "fabsim preview is not reproducible"
"$fabsim" preview "$work/paddle" --frames 1 --camera 3,-2,1.5 --target 1,0.5,0.2 --width 200 --height 120 \
  --out-dir "$work/pv_cam" -q > /dev/null 2> "$work/err" || fail "fabsim preview --camera: $(cat "$work/err")"
[ -s "$work/pv_cam/preview.0001.png" ] || fail "fabsim preview --camera wrote no PNG"
if cmp -s "$work/pv_auto/preview.0001.png" "$work/pv_cam/preview.0001.png"; then fail "another camera drew the same image"; fi
"$fabsim" preview "$work/paddle" -q > /dev/null 2>&1 || fail "fabsim preview into OUT/preview"
cmp -s "$work/pv_auto/preview.0001.png" "$work/paddle/preview/preview.0001.png" || fail "OUT/preview was not redrawn"
if find "$work/pv_auto" "$work/paddle/preview" -name '.*tmp*' | grep -q .; then fail "fabsim preview left temporaries"; fi
expect_usage_error "is not a fabsim output folder (it has no scene.resolved.json)" preview "$work/mine"
expect_usage_error "the output folder is required" preview
expect_usage_error "--frames: frame 7 is not a complete frame of" preview "$work/paddle" --frames 7
expect_usage_error "--end-frame: frame 9 is not a complete frame of" preview "$work/paddle" --start-frame 0 --end-frame 9
expect_usage_error '--frames: expected frame numbers FIRST-LAST' preview "$work/paddle" --frames 3-1
expect_usage_error '--camera: expected three numbers x,y,z' preview "$work/paddle" --camera 1,2
expect_usage_error "--target: the camera position and its target are the same point" preview "$work/paddle" --camera 1,1,1 --target 1,1,1
expect_usage_error "--fov: must be between 0 and 179" preview "$work/paddle" --fov 180
cp -r "$work/paddle" "$work/paddle_broken"
rm "$work/paddle_broken/surface/surface.0001.vdb"
expect_usage_error "surface.0001.vdb: is missing, though stats.jsonl lists frame 1" preview "$work/paddle_broken"
# A damaged later frame: refused with its file named, and frame 0's preview, drawn before the
# damage is found, is not replaced (all frames or none; it was replaced).
echo "not a vdb" > "$work/paddle_broken/surface/surface.0001.vdb"
cp "$work/paddle_broken/preview/preview.0000.png" "$work/pv_before.png"
expect_usage_error "surface.0001.vdb: not a readable OpenVDB file" preview "$work/paddle_broken" --width 200 --height 120
grep -qF "no preview was written or replaced" "$work/err" || fail "failed preview message: $(cat "$work/err")"
cmp -s "$work/pv_before.png" "$work/paddle_broken/preview/preview.0000.png" || fail "a failed preview replaced frame 0's PNG"
if ls -A "$work/paddle_broken/preview" | grep -q '^\.'; then fail "a failed preview left temporaries"; fi

# expect_whole_frames DIR N WHEN: frames 0 to N-1 have every file, frame N has none.
expect_whole_frames() {
  local f n p
  for f in $(seq 0 "$2"); do
    n=$(printf "%04d" "$f")
    for p in particles/particles.$n.vdb surface/surface.$n.vdb surface/surface.$n.obj preview/preview.$n.png; do
      if [ "$f" -lt "$2" ]; then [ -s "$1/$p" ] || fail "frame $f misses $p $3"
      else [ ! -e "$1/$p" ] || fail "half a frame $3: frame $f left $p"; fi
    done
  done
}

# Outputs are whole or absent: a write that fails (here: a file-size limit, like a full disk) exits
# with 3, leaves no temporary and no file of the failed frame, and summary.json says why. At
# 32^3 the limit (1850 KiB) first stops the OBJ of frame 12, after its particles and surface VDB.
sed 's/"resolution": 48/"resolution": 32/; s/"frames": 40/"frames": 30/; s/"output": {/"output": { "checkpoint_every": 0,/' \
  "$src/examples/dam_break.json" > "$work/grow.json"
(ulimit -f 1850; exec "$fabsim" run "$work/grow.json" --out "$work/full" --threads 1 -q > /dev/null 2> "$work/err")
code=$?
[ $code -eq 3 ] || fail "a failed write exit code $code: $(cat "$work/err")"
grep -q "I/O error: writing .* failed" "$work/err" || fail "failed-write message: $(cat "$work/err")"
grep -q '"status": "error"' "$work/full/summary.json" || fail "no error status in summary.json"
grep -q '"reason": "writing [^"]*/[a-z]*\.[0-9]\{4\}\.[a-z]* failed' "$work/full/summary.json" || fail "no reason naming the file in summary.json"
if find "$work/full" -name '.*tmp*' | grep -q .; then fail "a failed write left temporaries: $(find "$work/full" -name '.*tmp*')"; fi
failed=$(wc -l < "$work/full/stats.jsonl")
[ "$failed" -ge 1 ] || fail "the write failed before frame 0 was complete"
expect_whole_frames "$work/full" "$failed" "after a failed write"

# Ctrl-C: the run stops after the frame in progress, with every written frame complete.
sed 's/"resolution": 48/"resolution": 20/; s/"frames": 40/"frames": 400/' "$src/examples/dam_break.json" > "$work/long.json"
"$fabsim" run "$work/long.json" --out "$work/long" --threads 1 -q > "$work/run.log" 2>&1 &
pid=$!
wait_for_frames "$work/long" 3
# Previews of the running folder: only frames stats.jsonl lists, each PNG whole.
"$fabsim" preview "$work/long" --out-dir "$work/long_pv" -q > /dev/null 2> "$work/err" || fail "fabsim preview of a running folder: $(cat "$work/err")"
kill -INT $pid
wait $pid
code=$?
[ $code -eq 130 ] || fail "SIGINT exit code $code (log: $(cat "$work/run.log"))"
grep -q "interrupted after" "$work/run.log" || fail "no interruption summary"
lines=$(wc -l < "$work/long/stats.jsonl")
last=$((lines - 1))
[ "$last" -lt 400 ] || fail "did not stop early"
for f in $(seq 0 "$last"); do
  n=$(printf "%04d" "$f")
  for p in particles/particles.$n.vdb surface/surface.$n.vdb surface/surface.$n.obj preview/preview.$n.png; do
    [ -s "$work/long/$p" ] || fail "frame $f missing $p"
  done
done
next=$(printf "%04d" $((last + 1)))
[ ! -e "$work/long/preview/preview.$next.png" ] || fail "a frame beyond stats.jsonl exists"
drawn=$(ls "$work/long_pv" | wc -l)
[ "$drawn" -ge 3 ] && [ "$drawn" -le "$lines" ] || fail "fabsim preview of a running folder drew $drawn frames (stats.jsonl: $lines)"
for f in $(seq 0 $((drawn - 1))); do
  [ -s "$work/long_pv/preview.$(printf "%04d" "$f").png" ] || fail "fabsim preview of a running folder skipped frame $f"
done
if find "$work/long" -name '.*tmp*' | grep -q .; then fail "temporary files left behind"; fi
grep -q '"interrupted": true' "$work/long/summary.json" || fail "summary does not say interrupted"
grep -q '"status": "interrupted"' "$work/long/summary.json" || fail "summary status is not interrupted"
grep -q '"reason": "stopped on request' "$work/long/summary.json" || fail "summary gives no reason"

# A second Ctrl-C stops at once: the frame in progress is discarded (no file of it, no
# temporary), every frame in stats.jsonl is complete, and summary.json says so.
sed 's/"frames": 40/"frames": 400/' "$src/examples/dam_break.json" > "$work/slow.json"
"$fabsim" run "$work/slow.json" --out "$work/twice" --threads 1 -q > "$work/run.log" 2>&1 &
pid=$!
wait_for_frames "$work/twice" 2
kill -INT $pid
sleep 0.05
kill -INT $pid
wait $pid
code=$?
[ $code -eq 130 ] || fail "second SIGINT exit code $code (log: $(cat "$work/run.log"))"
grep -q '"status": "aborted"' "$work/twice/summary.json" || fail "summary status after a second SIGINT: $(cat "$work/twice/summary.json")"
grep -q '"reason": "stopped at once on a second request' "$work/twice/summary.json" || fail "no reason after a second SIGINT"
lines=$(wc -l < "$work/twice/stats.jsonl")
expect_whole_frames "$work/twice" "$lines" "after a second SIGINT"
if find "$work/twice" -name '.*tmp*' | grep -q .; then fail "temporary files left after a second SIGINT"; fi
# Checkpoints and --resume: a run killed with SIGKILL in the middle of a frame (after its
# checkpoint of frame 3) and resumed writes the same frames, stats and probes, byte for byte, as
# an uninterrupted run (PLY and OBJ: the VDB writer puts a random UUID in every file).
cat > "$work/ckpt.json" <<'JSON'
{"version": 1, "domain": {"min": [0,0,0], "max": [1,1,1], "resolution": 16}, "time": {"frames": 10},
 "liquid": [{"shape": {"type": "box", "min": [0,0,0], "max": [0.4,1,0.6]}}],
 "probes": [{"name": "near_wall", "position": [0.05, 0.5, 0.01]}],
 "output": {"checkpoint_every": 3, "particles": {"vdb": false, "ply": true}, "surface": {"vdb": false},
            "preview": {"enabled": false}}}
JSON
"$fabsim" run "$work/ckpt.json" --out "$work/whole" --threads 1 -q > /dev/null 2>&1 || fail "checkpoint scene run"
"$fabsim" run "$work/ckpt.json" --out "$work/killed" --threads 1 -q > /dev/null 2>&1 &
pid=$!
# Killed as soon as the checkpoint of frame 3 appears: it lives until frame 9's replaces it, about
# 0.17 s of this 16^3 run on the CI machine, which a 0.05 s poll and a 0.15 s sleep could miss.
for _ in $(seq 1 6000); do [ -f "$work/killed/checkpoint/checkpoint.0003.fabck" ] && break; sleep 0.01; done
kill -KILL $pid
wait $pid 2> /dev/null
[ -f "$work/killed/checkpoint/checkpoint.0003.fabck" ] || fail "no checkpoint of frame 3 before the SIGKILL"
[ ! -f "$work/killed/summary.json" ] || fail "the run ended before the SIGKILL (make it longer)"
killed_after=$(($(wc -l < "$work/killed/stats.jsonl") - 1))
"$fabsim" run "$work/ckpt.json" --out "$work/killed" --resume --threads 1 > "$work/run.log" 2> "$work/err" ||
  fail "--resume after a SIGKILL: $(cat "$work/err")"
grep -q "resumed:  from the checkpoint of frame [36]" "$work/run.log" || fail "no resume message: $(cat "$work/run.log")"
[ "$(strip_timing "$work/whole/stats.jsonl")" = "$(strip_timing "$work/killed/stats.jsonl")" ] ||
  fail "stats.jsonl of the resumed run differs from the uninterrupted run's"
cmp -s "$work/whole/probes.csv" "$work/killed/probes.csv" || fail "probes.csv of the resumed run differs"
for f in $(seq 0 10); do
  n=$(printf "%04d" "$f")
  for p in particles/particles.$n.ply surface/surface.$n.obj; do
    cmp -s "$work/whole/$p" "$work/killed/$p" || fail "resumed $p differs from the uninterrupted run's (killed after frame $killed_after)"
  done
done
[ ! -e "$work/killed/particles/particles.0011.ply" ] || fail "a frame beyond the run"
if find "$work/killed" -name '.*tmp*' | grep -q .; then fail "temporaries left after a resume"; fi
[ "$(ls "$work/killed/checkpoint" | wc -l)" -eq 2 ] || fail "not two checkpoints kept: $(ls "$work/killed/checkpoint")"

# A checkpoint the disk refuses (0.64 MB at 16^3, over a 500 KiB file-size limit; the frame's
# files are smaller) ends the run with exit 3 after that frame (3), which stats.jsonl lists.
(ulimit -f 500; exec "$fabsim" run "$work/ckpt.json" --out "$work/ckfull" --threads 1 -q > /dev/null 2> "$work/err")
code=$?
[ $code -eq 3 ] || fail "a failed checkpoint write exit code $code: $(cat "$work/err")"
grep -q "I/O error: writing .*/checkpoint/checkpoint.0003.fabck failed" "$work/err" || fail "failed checkpoint message: $(cat "$work/err")"
[ "$(wc -l < "$work/ckfull/stats.jsonl")" -eq 4 ] || fail "stats.jsonl after a failed checkpoint: $(wc -l < "$work/ckfull/stats.jsonl") lines"
[ -s "$work/ckfull/particles/particles.0003.ply" ] || fail "frame 3 is incomplete after its checkpoint failed"
if find "$work/ckfull" -name '.*tmp*' | grep -q .; then fail "a failed checkpoint left a temporary"; fi

# Frame ranges and the frame offset: files numbered as the animation's frames; bad values exit 2.
"$fabsim" run "$work/ckpt.json" --out "$work/range" --frame-offset 1001 --start-frame 1003 --end-frame 1004 -q \
  > /dev/null 2>&1 || fail "a frame range run"
[ "$(ls "$work/range/particles")" = "$(printf 'particles.1003.ply\nparticles.1004.ply')" ] ||
  fail "frame range files: $(ls "$work/range/particles")"
cmp -s "$work/whole/particles/particles.0003.ply" "$work/range/particles/particles.1004.ply" ||
  fail "frame 1004 (offset 1001) is not the run's frame 3"
expect_usage_error "--resume: $work/fresh holds no run to resume" run "$work/ckpt.json" --out "$work/fresh" --resume
expect_usage_error "--resume: give --resume" run "$work/ckpt.json" --out "$work/whole" --resume --overwrite
expect_usage_error "--start-frame: 5 is after the last frame, 3; give a start at or before it" \
  run "$work/ckpt.json" --out "$work/fresh" --start-frame 5 --end-frame 3
expect_usage_error "--end-frame: give --frames (how many frames) or --end-frame" \
  run "$work/ckpt.json" --out "$work/fresh" --frames 3 --end-frame 4
expect_usage_error "--start-frame: 1000 comes before the shot's first frame 1001 (output.frame_offset)" \
  run "$work/ckpt.json" --out "$work/fresh" --frame-offset 1001 --start-frame 1000
expect_usage_error '--start-frame: expected a whole number from 0 to 2000000, got "ten"' \
  run "$work/ckpt.json" --out "$work/fresh" --start-frame ten
expect_usage_error "--frame-offset: must be from 0 to 1000000, got -1" run "$work/ckpt.json" --out "$work/fresh" --frame-offset=-1
[ ! -e "$work/fresh" ] || fail "a refused frame range or resume created the output folder"
sed 's/"solver": {/"solver": {"cfl": 0.5, /; s/"time": {/"solver": {"cfl": 0.5}, "time": {/' "$work/ckpt.json" > "$work/changed.json"
expect_usage_error "--resume: the scene differs from the one" run "$work/changed.json" --out "$work/whole" --resume
grep -qF "solver.cfl: 1.0 in the checkpoint, 0.5 now" "$work/err" || fail "changed-scene message: $(cat "$work/err")"

echo "cli end-to-end: ok (stopped cleanly after frame $last; at once after frame $((lines - 1)))"
