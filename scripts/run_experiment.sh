#!/usr/bin/env bash
# The verifier's experiment: bdpm-verify run, the rays chosen, and check, with the declared second look
# (paper_notes.md 5.2, "The second look"): when the first run leaves a sub-claim UNDECIDED and none FAILs, a
# second run with the next seed into OUT.second, and the verdicts of the two pooled. Then the report (the
# pooled verdicts when there was a second look). `make run`, `make verify-ci` and the CTest gate run it.
# usage: scripts/run_experiment.sh BUILD_DIR SCENE OUT PROFILE [SEED]
# Exits with the last check's status: 0 when every claim is PASS or SKIP, 1 when one FAILs, 3 when none FAILs
# but one is UNDECIDED, 2 on missing or malformed input, 4 on an internal error. The steps of the runs go to
# stderr.
set -uo pipefail
build=$1 scene=$2 out=$3 profile=$4 seed=${5:-1}
rm -rf "$out" "$out.second"
"$build/bdpm-verify" run --profile "$profile" --seed "$seed" "$scene" "$out" >&2 || exit $?
for chosen in "$out"/R*/optimal/optimal.json; do
  value() { "$build/bdpm" query "$chosen" "$1"; }
  echo "$(dirname "$(dirname "$chosen")"): N_L = $(value light_paths), n_C = $(value n_C), \
predicted sigma = $(value sigma_predicted)"
done
runs=("$out")
"$build/bdpm-verify" check "$out"
status=$?
if [ "$status" -eq 3 ]; then
  second=$((seed + 1))
  echo "== second look: a run with seed $second, judged pooled with the first"
  "$build/bdpm-verify" run --profile "$profile" --seed "$second" "$scene" "$out.second" >&2 || exit $?
  runs+=("$out.second")
  "$build/bdpm-verify" check "${runs[@]}"
  status=$?
fi
"$build/bdpm-verify" report "${runs[@]}" || exit $?
echo "report: $out/report.html"
exit $status
