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

"$fabsim" validate "$src/examples/moving_paddle.json" > "$work/resolved.json" 2> /dev/null || fail "validate"
grep -q '"transfer": "apic"' "$work/resolved.json" || fail "validate output lacks defaults"

# --up-axis takes z or y only, and replaces the scene's output.up_axis (shown by validate).
if "$fabsim" run "$src/examples/dam_break.json" --out "$work/up" --up-axis x 2> "$work/err"; then fail "--up-axis x accepted"; fi
grep -q -- "--up-axis" "$work/err" || fail "bad --up-axis not named: $(cat "$work/err")"
[ ! -e "$work/up" ] || fail "bad --up-axis created its output folder"
"$fabsim" validate "$src/examples/dam_break.json" --up-axis y > "$work/resolved_y.json" 2> /dev/null || fail "validate --up-axis y"
grep -q '"up_axis": "y"' "$work/resolved_y.json" || fail "--up-axis y not in the resolved scene"

# Ctrl-C: the run stops after the frame in progress, with every written frame complete.
sed 's/"resolution": 48/"resolution": 20/; s/"frames": 40/"frames": 400/' "$src/examples/dam_break.json" > "$work/long.json"
"$fabsim" run "$work/long.json" --out "$work/long" --threads 1 -q > "$work/run.log" 2>&1 &
pid=$!
for _ in $(seq 1 600); do
  [ -f "$work/long/stats.jsonl" ] && [ "$(wc -l < "$work/long/stats.jsonl")" -ge 3 ] && break
  sleep 0.1
done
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
if find "$work/long" -name '.*tmp*' | grep -q .; then fail "temporary files left behind"; fi
grep -q '"interrupted": true' "$work/long/summary.json" || fail "summary does not say interrupted"
echo "cli end-to-end: ok (stopped cleanly after frame $last)"
