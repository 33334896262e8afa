#!/usr/bin/env bash
# A busy neighbour for the loaded-machine runs: renders the scene again and again on 2 threads (memory and
# caches in use, as another renderer on a CI runner would) until killed.
# usage: scripts/cpu_load.sh BUILD_DIR SCENE
set -uo pipefail
build=${1:?usage: cpu_load.sh BUILD_DIR SCENE} scene=${2:?usage: cpu_load.sh BUILD_DIR SCENE}
out=$(mktemp -d)
trap 'rm -rf "$out"; exit 0' INT TERM EXIT
while :; do
  "$build/bdpm" render "$scene" --out "$out/render" --iterations 400 --threads 2 --seed $RANDOM > /dev/null 2>&1 || sleep 1
done
