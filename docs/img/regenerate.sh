#!/usr/bin/env bash
# Regenerates the README gallery: the four kinds of `imp plot` for four examples.
# Run from anywhere: `bash docs/img/regenerate.sh`. The output is deterministic, so a
# diff after regenerating means the figures changed.
set -euo pipefail
cd "$(dirname "$0")/../.."
# The figures do not depend on the build profile (no fast-math: the same floating-point
# operations either way), so the debug binary of the test command serves; set IMP to
# use another, e.g. `IMP=target/release/imp` after a release build.
if [ -z "${IMP:-}" ]; then
    cargo build --quiet --bin imp
fi
imp=${IMP:-target/debug/imp}
for example in moving_invader redundant_arm pick_and_place panda_place; do
    for kind in potential trajectory gyration timeseries; do
        extra=()
        if [ "$kind" = potential ]; then
            extra=(--arrows)
        fi
        # The Panda's task moves down in z: its motion is drawn in the x-z plane.
        if [ "$example" = panda_place ] && [ "$kind" != potential ]; then
            extra+=(--plane xz)
        fi
        "$imp" plot "examples/$example.imp" --kind "$kind" "${extra[@]}" \
            -o "docs/img/$example-$kind.svg"
    done
done
