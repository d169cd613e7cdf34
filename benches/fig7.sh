#!/usr/bin/env bash
# Samples/s of caustica and of Mitsuba 3 (the peer) on fig7 at 512x512, in
# one run on one machine, for BENCHMARKS.md. Needs `pip install mitsuba`;
# llvm_ad_rgb needs LLVM >= 16 (Debian 12: apt-get install libllvm19).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup
spp=${SPP:-32}
cargo build --release --locked -q
./target/release/caustica bench scenes/fig7.toml --spp "$spp" --repeat 3
python3 benches/mitsuba/bench.py scenes/fig7.toml --variant scalar_rgb --spp "$spp"
llvm=$(ldconfig -p | awk '/libLLVM.so.19/ {print $NF; exit}')
if [ -n "$llvm" ]; then
  DRJIT_LIBLLVM_PATH=$llvm python3 benches/mitsuba/bench.py scenes/fig7.toml --variant llvm_ad_rgb --spp "$spp"
else
  echo "libLLVM 19 not found: skipping Mitsuba llvm_ad_rgb"
fi
