#!/usr/bin/env bash
# The ci profile on many fresh seeds, optionally beside a busy neighbour: how often each verdict comes out.
# usage: scripts/verify_seeds.sh BUILD_DIR SCENE OUT FIRST_SEED COUNT [loaded]
# Writes OUT/summary.tsv (seed, exit status, wall seconds, the sub-claims not PASS or SKIP) and prints a tally.
set -uo pipefail
build=$1 scene=$2 out=$3 first=$4 count=$5 load=${6:-}
mkdir -p "$out"
summary="$out/summary.tsv"
printf 'seed\tstatus\twall_s\tloaded\tnot_pass\n' > "$summary"
loader=
stop() { [ -n "$loader" ] && kill -- "$loader" 2> /dev/null; wait 2> /dev/null; }
trap 'stop; exit 130' INT TERM
if [ "$load" = loaded ]; then
  "$(dirname "$0")/cpu_load.sh" "$build" "$scene" &
  loader=$!
fi
for ((seed = first; seed < first + count; ++seed)); do
  run="$out/seed$seed"
  rm -rf "$run"
  start=$(date +%s)
  "$build/bdpm-verify" run --profile ci --seed "$seed" "$scene" "$run" > "$run.run.log" 2>&1
  status=$?
  if [ $status -eq 0 ]; then
    "$build/bdpm-verify" check "$run" > "$run.check" 2>&1
    status=$?
  fi
  wall=$(($(date +%s) - start))
  others=$(grep -E '^(FAIL|UNDECIDED) ' "$run.check" 2> /dev/null | awk '{printf "%s %s %s; ", $1, $2, $3}')
  printf '%s\t%s\t%s\t%s\t%s\n' "$seed" "$status" "$wall" "${load:-quiet}" "$others" >> "$summary"
  echo "seed $seed: exit $status in ${wall}s ${others}" >&2
done
stop
awk -F'\t' 'NR > 1 { n++; tally[$2]++ } END { for (s in tally) printf "exit %s: %d of %d runs\n", s, tally[s], n }' "$summary"
