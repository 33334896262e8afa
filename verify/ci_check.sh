#!/usr/bin/env bash
# CTest entry: the ci profile end to end (run + check + report), with the declared second look
# (paper_notes.md 5.2, "The second look"): when the first run leaves a claim UNDECIDED and none FAILs, a
# second run with its own seed, and the verdicts of the two pooled. Args: BUILD_DIR OUT.
set -euo pipefail
BUILD_DIR=${1:?usage: ci_check.sh BUILD_DIR OUT}
OUT=${2:?usage: ci_check.sh BUILD_DIR OUT}
SOURCE_DIR=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$OUT"
"$BUILD_DIR/bdpm-verify" run --profile ci "$SOURCE_DIR/scenes/cornell_paper.scene" "$OUT"
status=0
"$BUILD_DIR/bdpm-verify" check "$OUT" || status=$?
"$BUILD_DIR/bdpm-verify" report "$OUT"
echo "report: $OUT/report.html"
if [ "$status" -eq 3 ]; then
    echo "== second look: a run with seed 2, judged pooled with the first"
    rm -rf "$OUT.second"
    "$BUILD_DIR/bdpm-verify" run --profile ci --seed 2 "$SOURCE_DIR/scenes/cornell_paper.scene" "$OUT.second"
    status=0
    "$BUILD_DIR/bdpm-verify" check "$OUT" "$OUT.second" || status=$?
fi
exit $status
