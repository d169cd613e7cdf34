#!/usr/bin/env bash
# BVH build time, node count and samples/s for the bunny and the two dragons
# (3.6k, 202k, 871k triangles) in the seed's room at 512x512, all with
# max_bounces 16, beside Mitsuba 3's llvm_ad_rgb on the same scenes, in one
# run. The dragons are not in the repository: put dragon-202k.obj and
# dragon-871k.obj into scenes/meshes/ first (see README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup
spp=${SPP:-8}
cargo build --release --locked -q
llvm=$(ldconfig -p | awk '/libLLVM.so.19/ {print $NF; exit}')
for scene in fig10 dragon-202k dragon; do
  ./target/release/caustica bench "scenes/$scene.toml" --width 512 --height 512 --spp "$spp" --max-bounces 16 --repeat 3
  if [ -n "$llvm" ]; then
    DRJIT_LIBLLVM_PATH=$llvm python3 benches/mitsuba/bench.py "scenes/$scene.toml" --variant llvm_ad_rgb --spp "$spp" --max-bounces 16
  fi
done
