#!/bin/sh
# Instructions per call of the runtime's hot calls, counted by callgrind (repeatable
# under load, unlike times). Builds runtime/benches/count.rs in the bench profile and
# runs each measurement under `valgrind --tool=callgrind`, collecting only inside its
# `measure_*` function; prints `name instructions-per-call`.
#
# Usage: sh benches/count.sh [NAME...]   (no names: every measurement)
set -eu
cd "$(dirname "$0")/.."
cargo bench -p imp-runtime --bench count --no-run 2>/dev/null
bin=$(ls -t target/release/deps/count-* | grep -v '\.d$' | head -n 1)
iterations=640
names=${*:-$("$bin" list)}
for name in $names; do
    total=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null \
        --toggle-collect='*measure_*' "$bin" "$name" 2>&1 |
        sed -n 's/.*Collected : *\([0-9]*\).*/\1/p')
    printf '%-32s %8s\n' "$name" "$((total / iterations))"
done
