#!/usr/bin/env bash
# make fuzz: runs every libFuzzer harness built in BUILD_DIR for SECONDS
# each, with ASan+UBSan (built in), a 1 s per-input timeout and a 2 GB
# memory limit. Exits non-zero if any harness found a crash, leak, timeout
# or out-of-memory input (saved under BUILD_DIR/artifacts/<harness>/).
# FUZZ_HARNESSES="image film" runs only those.
set -uo pipefail
BUILD_DIR=${1:?usage: run.sh BUILD_DIR SECONDS}
SECONDS_EACH=${2:-60}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
failed=()
for harness in ${FUZZ_HARNESSES:-scene obj mtl image film}; do
    binary="$BUILD_DIR/tests/fuzz/fuzz_$harness"
    [ -x "$binary" ] || { echo "fuzz: $binary not built" >&2; exit 1; }
    corpus="$BUILD_DIR/corpus/$harness"
    artifacts="$BUILD_DIR/artifacts/$harness/"
    mkdir -p "$corpus" "$artifacts"
    echo "fuzz: $harness for ${SECONDS_EACH}s"
    if ! ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
        "$binary" "$corpus" "$ROOT/tests/fuzz/corpus/$harness" -max_total_time="$SECONDS_EACH" -timeout=1 \
        -rss_limit_mb=2048 -malloc_limit_mb=2048 -max_len=65536 -artifact_prefix="$artifacts" \
        -print_final_stats=1 > "$BUILD_DIR/fuzz-$harness.log" 2>&1; then
        failed+=("$harness")
        echo "fuzz: $harness FAILED; see $BUILD_DIR/fuzz-$harness.log and $artifacts" >&2
    fi
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb" "$BUILD_DIR/fuzz-$harness.log" | sed "s/^/fuzz:   $harness /"
done
if [ ${#failed[@]} -gt 0 ]; then
    echo "fuzz: failures in: ${failed[*]}" >&2
    exit 1
fi
echo "fuzz: every harness ran ${SECONDS_EACH}s without a crash, leak, timeout or OOM"
