#!/usr/bin/env bash
# fuzz/run_fuzzers.sh BUILD_DIR SOURCE_DIR SECONDS: runs the libFuzzer program on every reader for SECONDS
# each, from the seeds of bdpm_fuzz_seeds (the corpus grows in BUILD_DIR/fuzz-corpus across runs). A crash,
# hang or allocation beyond the target's bound saves its input in BUILD_DIR/fuzz-crashes/NAME/ and fails.
set -euo pipefail
build=$1
source=$2
seconds=$3
corpus=$build/fuzz-corpus
"$build/bdpm_fuzz_seeds" "$source" "$corpus" > "$build/fuzz-targets.txt"
status=0
while read -r name max_len malloc_mb; do
    mkdir -p "$build/fuzz-crashes/$name"
    log=$build/fuzz-$name.log
    if BDPM_FUZZ_TARGET=$name "$build/bdpm_fuzz" "$corpus/$name" -dict="$corpus/$name.dict" \
        -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -malloc_limit_mb="$malloc_mb" \
        -rss_limit_mb=2048 -artifact_prefix="$build/fuzz-crashes/$name/" -print_final_stats=1 < /dev/null 2> "$log"; then
        verdict=ok
    else
        verdict="FAILED (input in $build/fuzz-crashes/$name/, log $log)"
        status=1
    fi
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    echo "fuzz $name: ${runs:-?} inputs in ${seconds}s: $verdict"
done < "$build/fuzz-targets.txt"
exit $status
