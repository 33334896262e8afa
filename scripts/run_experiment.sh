#!/usr/bin/env bash
# The verifier's experiment: bdpm-verify run, report and check; prints the rays chosen and the verdicts.
# usage: scripts/run_experiment.sh BUILD_DIR SCENE OUT PROFILE [SEED]
# Exits with check's status: 0 when every claim is PASS or SKIP, 1 when one FAILs, 3 when none FAILs but one
# is UNDECIDED, 2 on missing or malformed input, 4 on an internal error. The steps of the run go to stderr.
set -uo pipefail
build=$1 scene=$2 out=$3 profile=$4 seed=${5:-1}
rm -rf "$out"
"$build/bdpm-verify" run --profile "$profile" --seed "$seed" "$scene" "$out" >&2 || exit $?
"$build/bdpm-verify" report "$out" || exit $?
for chosen in "$out"/R*/optimal/optimal.json; do
  value() { "$build/bdpm" query "$chosen" "$1"; }
  echo "$(dirname "$(dirname "$chosen")"): N_L = $(value light_paths), n_C = $(value n_C), \
predicted sigma = $(value sigma_predicted)"
done
"$build/bdpm-verify" check "$out"
status=$?
echo "report: $out/report.html"
exit $status
