#!/usr/bin/env bash
# Two bdpm binaries side by side at the speed settings (paper_notes.md section 8), interleaved A, B, A, B...
# so that the machine's drift falls on both alike; prints, per binary, the medians over the runs of each run's
# median steady iteration (the first two left out): wall, and thread CPU of the light, camera and merge phases;
# and the median and quartiles of the per-pair ratios.
# With THREADS = 1 both binaries run on one CPU (AB_CPU, default 0): the two vCPUs of a VM can differ (a
# 1-thread render took 36-37 ms on one and 26 ms on the other, paper_notes.md section 8), and unpinned runs land
# on either.
# AB_SCENE names another scene file (default scenes/cornell_paper.scene).
# usage: scripts/ab_render.sh BDPM_A BDPM_B THREADS RUNS [extra bdpm render options, e.g. --pipeline wavefront]
set -euo pipefail
a=$1 b=$2 threads=$3 runs=$4
shift 4
pin=()
[ "$threads" = 1 ] && pin=(taskset -c "${AB_CPU:-0}")
scene=${AB_SCENE:-"$(cd "$(dirname "$0")/.." && pwd)/scenes/cornell_paper.scene"}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
trap 'exit 130' INT TERM
for ((run = 1; run <= runs; ++run)); do
  for side in A B; do
    binary=$a
    [ "$side" = B ] && binary=$b
    "${pin[@]}" "$binary" render "$scene" --out "$out/$side" --iterations 12 --light-paths 65536 --camera-paths 1 \
      --direct shadow --radius 0.0026 --threads "$threads" "$@" > /dev/null 2>&1
    python3 - "$out/$side/render.json" "$side" >> "$out/runs.txt" << 'EOF'
import json, statistics, sys
iterations = json.load(open(sys.argv[1]))["iterations"][2:]
print(sys.argv[2], *(statistics.median(i[k] for i in iterations) * 1e3 for k in ("wall", "cpu_L", "cpu_C", "cpu_M")))
EOF
    echo "run $run of $runs: $side" >&2
  done
done
python3 - "$out/runs.txt" << 'EOF'
import statistics, sys
rows = {"A": [], "B": []}
for line in open(sys.argv[1]):
    side, *values = line.split()
    rows[side].append([float(v) for v in values])
# Each pair's A/B ratio, run back to back, cancels the machine's drift between pairs; the median and the
# quartiles of those ratios say how far the verdict can be trusted.
print("ms per iteration   A        B      A/B of medians   pair A/B: median [quartiles]")
for k, name in enumerate(("wall", "cpu_L", "cpu_C", "cpu_M")):
    a, b = (statistics.median(r[k] for r in rows[s]) for s in "AB")
    pairs = sorted(x[k] / y[k] for x, y in zip(rows["A"], rows["B"]))
    q = statistics.quantiles(pairs, n=4) if len(pairs) > 1 else [pairs[0]] * 3
    print(f"{name:8s} {a:12.2f} {b:8.2f} {a / b:10.3f} {q[1]:16.3f} [{q[0]:.3f}, {q[2]:.3f}]")
EOF
