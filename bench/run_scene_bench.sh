#!/usr/bin/env bash
# Runs the dam-break scene benchmark for 64^3 and 128^3, 1 and 2 threads, CG tolerance 1e-3 and
# 1e-6, one process each, and prints one JSON line per configuration.
set -euo pipefail
bin=${1:-build/bench/fabsim_scene_bench}
for n in 64 128; do
  warm=6; meas=6
  [ "$n" -eq 128 ] && { warm=2; meas=1; }
  for t in 1 2; do
    for tol in 1e-3 1e-6; do
      "$bin" "$n" "$t" "$tol" "$warm" "$meas"
    done
  done
done
