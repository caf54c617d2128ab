#!/usr/bin/env bash
# Builds and runs the libFuzzer harnesses of tests/fuzz (clang-14, ASan + UBSan) in build-fuzz,
# apart from the normal GCC build.
#
#   scripts/fuzz.sh build                     configure and build build-fuzz
#   scripts/fuzz.sh run HARNESS [SECONDS]     fuzz one harness (default 600 s), single process
#   scripts/fuzz.sh list                      the harness names
#
# A run starts from the seed corpus tests/fuzz/corpus/HARNESS and keeps what it learns in
# build-fuzz/corpus/HARNESS (reused by the next run); crashes go to build-fuzz/artifacts/HARNESS/
# and the log (with libFuzzer's final cov:/ft:/corp: figures) to build-fuzz/logs/HARNESS.log.
# Copy a crash into tests/fuzz/regressions/HARNESS/ once it is fixed: fuzz_replay_test replays
# it in the normal test suite. Runs at nice 19 and without the build lock (they take minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
harnesses=(mesh_off mesh_obj mesh_ply mesh_stl request upload)
out=build-fuzz
case "${1:-}" in
  build)
    scripts/install-deps.sh --fuzz
    BUILD_DIR=$out BUILD_TYPE=RelWithDebInfo CC=clang-14 CXX=clang++-14 scripts/build.sh \
      -DFUZZYGEO_FUZZ=ON -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14
    ;;
  run)
    h=${2:?harness name (scripts/fuzz.sh list)}
    seconds=${3:-600}
    [[ " ${harnesses[*]} " == *" $h "* ]] || { echo "unknown harness '$h'" >&2; exit 2; }
    mkdir -p "$out/corpus/$h" "$out/artifacts/$h" "$out/logs"
    # detect_leaks=0: every input builds a fresh handler; leaks are LeakSanitizer's job in the
    # ASan test build (scripts/test.sh), where they are reported with the whole test's context.
    ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      nice -n 19 "$out/tests/fuzz/${h}_fuzzer" "$out/corpus/$h" "tests/fuzz/corpus/$h" \
        -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -max_len=65536 \
        -print_final_stats=1 -artifact_prefix="$out/artifacts/$h/" 2>&1 | tee "$out/logs/$h.log" |
      grep -E "^#[0-9]+ +(INITED|DONE|pulse)|ERROR|SUMMARY|stat::|Done " || true
    ;;
  list) printf '%s\n' "${harnesses[@]}" ;;
  *) sed -n '2,12p' "$0" >&2; exit 2 ;;
esac
