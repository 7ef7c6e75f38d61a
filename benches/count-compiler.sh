#!/bin/sh
# Instructions of one call of the compiler, counted by callgrind (repeatable under
# load, unlike times). Builds compiler/benches/instructions.rs in the bench profile and runs
# each measurement under `valgrind --tool=callgrind`, collecting only inside its
# `measure_*` function; prints `kind primitives instructions`.
#
# Usage: sh benches/count-compiler.sh KIND PRIMITIVES...
#   KIND: compile (whole pipeline, every-kind task), parse, check, parse_check,
#   check_every_kind (parse + check of the every-kind task)
set -eu
cd "$(dirname "$0")/.."
cargo bench -p imp-compiler --bench instructions --no-run 2>/dev/null
bin=$(ls -t target/release/deps/instructions-* | grep -v '\.d$' | head -n 1)
kind=$1
shift
for primitives in "$@"; do
    total=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null \
        --toggle-collect='*measure_*' "$bin" "$kind" "$primitives" 2>&1 |
        sed -n 's/.*Collected : *\([0-9]*\).*/\1/p')
    printf '%-12s %8s %14s\n' "$kind" "$primitives" "$total"
done
