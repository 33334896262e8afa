#!/usr/bin/env bash
# CTest entry: the ci profile end to end (run + check + report). Args: BUILD_DIR OUT.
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
exit $status
