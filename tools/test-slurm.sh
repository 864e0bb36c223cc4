#!/usr/bin/env bash
# The Slurm half of the test suite: starts the single-node cluster of
# tools/slurm-local.sh (installing Debian's slurm-wlm and munge if needed) and
# runs the tests of `--backend slurm` against it, one at a time (they share
# the cluster's two CPUs).
set -euo pipefail
cd "$(dirname "$0")/.."

eval "$(bash tools/slurm-local.sh start)"
cargo test --quiet -p lunarlab-cli --test slurm -- --ignored --test-threads=1 "$@"
