#!/usr/bin/env bash
# Regenerates the README gallery: the four kinds of `imp plot` for two examples.
# Run from anywhere: `bash docs/img/regenerate.sh`. The output is deterministic, so a
# diff after regenerating means the figures changed.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet --bin imp
imp=target/release/imp
for example in moving_invader redundant_arm; do
    for kind in potential trajectory gyration timeseries; do
        extra=()
        if [ "$kind" = potential ]; then
            extra=(--arrows)
        fi
        "$imp" plot "examples/$example.imp" --kind "$kind" "${extra[@]}" \
            -o "docs/img/$example-$kind.svg"
    done
done
