#!/usr/bin/env bash
# The 10^7-step soak of tests/ekf_invariants.rs: a streamed random input (rates up to sensor
# saturation, gaps within and beyond [time_gaps] max_s, dropouts) through the default MAGYQ
# config, mekf_robust and euler_dcm, checking P symmetric positive definite, quaternions unit and the
# state finite after every step. Release build; runs at low priority, one test at a time.
#
#   tools/soak.sh [test-name-filter]      default: every soak_* test
set -uo pipefail
cd "$(dirname "$0")/.."
export CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-2}"
filter="${1:-soak_}"
MAGYQ_SOAK_STEPS="${MAGYQ_SOAK_STEPS:-10000000}" \
  nice -n 10 cargo test --release --test ekf_invariants -- --nocapture --test-threads=1 "$filter"
