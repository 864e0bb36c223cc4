#!/usr/bin/env bash
# The Slurm half of the test suite: starts the single-node cluster of
# tools/slurm-local.sh (installing Debian's slurm-wlm and munge if needed) and
# runs the tests of `--backend slurm` against it, one at a time (they share
# the cluster's two CPUs).
set -euo pipefail
cd "$(dirname "$0")/.."

eval "$(bash tools/slurm-local.sh start)"
# `--workspace`, as in `cargo test --workspace`, so that the features and
# the build are the same and nothing is rebuilt.
cargo test --quiet --workspace --test slurm -- --ignored --test-threads=1 "$@"
