#!/usr/bin/env bash
# Regenerates the README gallery: the four kinds of `imp plot` for five examples (the
# invader of Fig. 4, the redundant arm of Fig. 5, the nine-phase pick and place, the
# Panda's three-dimensional place and the peg in a chamfered hole), into docs/img/.
#
# Run from anywhere: `bash scripts/regenerate.sh`. It builds the release binary and
# draws with it (a long run is quick there); set IMP to draw with another binary. The
# output is deterministic, so a diff after regenerating means a figure changed.
#
# Look at every figure before committing it: with PREVIEW=DIR each one is also written
# as a PNG into DIR (the same drawing through the bitmap backend, with the embedded
# font), to be opened in an image viewer.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${IMP:-}" ]; then
    cargo build --release --quiet --bin imp
fi
imp=${IMP:-target/release/imp}
preview=${PREVIEW:-}
if [ -n "$preview" ]; then
    mkdir -p "$preview"
fi
for example in moving_invader redundant_arm pick_and_place panda_place peg_in_hole; do
    for kind in potential trajectory gyration timeseries; do
        extra=()
        if [ "$kind" = potential ]; then
            extra=(--arrows)
        fi
        # The invader's dodge lasts about a second: ellipses every 0.25 s, where the
        # default (a round eighth of the run, 1 s) finds the end-point at home each time.
        if [ "$example" = moving_invader ] && [ "$kind" = gyration ]; then
            extra+=(--interval 0.25)
        fi
        # The peg's slot is 10 cm across: its potential is drawn around it, where the
        # labels of its five boxes have room.
        if [ "$example" = peg_in_hole ] && [ "$kind" = potential ]; then
            extra+=(--view 0.43,-0.29,0.57,-0.15)
        fi
        # The Panda's task moves down in z: its motion is drawn in the x-z plane.
        if [ "$example" = panda_place ] && [ "$kind" != potential ]; then
            extra+=(--plane xz)
        fi
        outputs=("docs/img/$example-$kind.svg")
        if [ -n "$preview" ]; then
            outputs+=("$preview/$example-$kind.png")
        fi
        for output in "${outputs[@]}"; do
            "$imp" plot "examples/$example.imp" --kind "$kind" "${extra[@]}" -o "$output"
        done
    done
done
