#!/usr/bin/env bash
# The paper's pipeline on one scene: estimate V, B, C -> time sums -> optimal rays -> render with them.
# usage: scripts/paper_pipeline.sh BDPM SCENE OUT [RADIUS]
set -euo pipefail
mkdir -p "$3"
bdpm=$1 scene=$2 out=$3 radius=${4:-0.0083}

"$bdpm" estimate "$scene" --out "$out/estimate" --iterations 32 --light-paths 10000 --camera-paths 8 \
  --radius "$radius" --bdd 1 --seed 1
"$bdpm" timing "$scene" --coeffs "$out/estimate/coeffs.exr" --out "$out/timing" --iterations 4 \
  --light-paths 10000 --radius "$radius" --bdd 1 --seed 2
"$bdpm" optimize --coeffs "$out/estimate/coeffs.exr" --timing "$out/timing/timing.json" --eps 0.1 \
  --nc-min 5 --nc-max 50 --out "$out/optimal" | tee "$out/chosen.txt"
light_paths=$("$bdpm" query "$out/optimal/optimal.json" light_paths)
"$bdpm" render "$scene" --out "$out/render" --camera-map "$out/optimal/optimal.exr" --light-paths "$light_paths" \
  --iterations 32 --radius "$radius" --bdd 1 --seed 3
"$bdpm" predict --coeffs "$out/estimate/coeffs.exr" --out "$out/predicted" --light-paths "$light_paths" \
  --camera-map "$out/render/render.exr"
echo "chosen rays and predicted noise: $(cat "$out/chosen.txt")"
echo "image: $out/render/render.png (EXR with mean, variance, N_C: $out/render/render.exr)"
