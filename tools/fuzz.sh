#!/usr/bin/env bash
# Builds the fuzz targets (fuzz/, its own Cargo package) and runs each for a bounded time,
# printing libFuzzer's final statistics (executions, coverage).
#
#   tools/fuzz.sh [seconds-per-target] [target...]     default: 60 s, every target
#
# Needs cargo-fuzz (`cargo install cargo-fuzz`). libFuzzer's instrumentation flags are
# nightly-only in name, so the stable toolchain is told to accept them (RUSTC_BOOTSTRAP=1);
# no sanitizer (`-s none`: the code is safe Rust), release with debug assertions and overflow
# checks (cargo-fuzz's default). One process on one core (no -jobs: libFuzzer would then log to
# fuzz-N.log files instead of printing its final statistics here). The seeds are fuzz/corpus/<target>/
# (committed); what the runs add goes to fuzz/work/<target>/ (not committed), crashes to
# fuzz/artifacts/<target>/.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs="${1:-60}"
shift || true
export RUSTC_BOOTSTRAP=1
export CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-2}"
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(cargo fuzz list)
fi
mkdir -p work
cargo fuzz build -s none >work/build.log 2>&1 || { tail -40 work/build.log; exit 1; }
bin=target/x86_64-unknown-linux-gnu/release
status=0
for t in "${targets[@]}"; do
    mkdir -p "work/$t" "artifacts/$t"
    dict=()
    [ -f "dict/$t.dict" ] && dict=("-dict=dict/$t.dict")
    echo "== $t: ${secs} s"
    log="work/$t.log"
    set +e
    "$bin/$t" "work/$t" "corpus/$t" "${dict[@]}" -max_total_time="$secs" \
        -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
        -artifact_prefix="artifacts/$t/" >"$log" 2>&1 &
    pid=$!
    wait $pid
    rc=$?
    # the target's scratch files (fuzz/src/lib.rs: magyq-fuzz-<pid> in /dev/shm or the temp dir)
    rm -rf "/dev/shm/magyq-fuzz-$pid" "${TMPDIR:-/tmp}/magyq-fuzz-$pid"
    set -e
    grep -E '^#[0-9]+.*(DONE|pulse|NEW|REDUCE)' "$log" | tail -1 || true
    grep -E '^stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb)' "$log" || true
    if [ $rc -ne 0 ]; then
        echo "!! $t stopped with status $rc (see fuzz/$log and fuzz/artifacts/$t/)"
        grep -E 'panicked|ERROR: libFuzzer|SUMMARY' "$log" | head -5 || true
        status=1
    fi
done
exit $status
