#!/usr/bin/env bash
# The verifier's experiment: bdpm-verify run, report and check; prints the rays chosen and the verdicts.
# usage: scripts/run_experiment.sh BUILD_DIR SCENE OUT PROFILE [SEED]
# Exits with check's status: 0 when every claim passes, 1 when one fails, 2 on missing or malformed input.
set -uo pipefail
build=$1 scene=$2 out=$3 profile=$4 seed=${5:-1}
rm -rf "$out"
"$build/bdpm-verify" run --profile "$profile" --seed "$seed" "$scene" "$out" > /dev/null || exit $?
"$build/bdpm-verify" report "$out" || exit $?
for chosen in "$out"/R*/optimal/optimal.json; do
  echo "$(dirname "$(dirname "$chosen")"): N_L = $(sed -n 's/^  "light_paths": \([0-9]*\),$/\1/p' "$chosen"), \
n_C = $(sed -n 's/^  "n_C": \(.*\),$/\1/p' "$chosen"), predicted sigma = $(sed -n 's/^  "sigma_predicted": \(.*\),$/\1/p' "$chosen")"
done
"$build/bdpm-verify" check "$out"
status=$?
echo "report: $out/report.html"
exit $status
