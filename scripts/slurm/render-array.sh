#!/usr/bin/env bash
# Renders a scene split over a Slurm cluster: a job array of PARTS tasks,
# task K rendering sample indices K·SPP/PARTS .. (K+1)·SPP/PARTS of the
# scene's seed into OUTDIR/part_K.state, then a merge job that waits for
# them all (--dependency=afterok) and writes OUTDIR/NAME.exr and .png:
# the image one render of SPP samples per pixel makes (to f32 rounding).
#
# usage: scripts/slurm/render-array.sh SCENE SPP PARTS OUTDIR [render options...]
#   e.g. scripts/slurm/render-array.sh scenes/dragon.toml 4096 16 /shared/dragon --width 1920 --height 1080
# environment:
#   CAUSTICA     the caustica binary, on a path every node sees (default: caustica on PATH)
#   SBATCH_ARGS  extra sbatch options for the parts, e.g. "--partition=gpu --gres=gpu:1"
#   WAIT=1       block until the merge job ends (sbatch --wait); exit with its status
# Prints the two job ids. The states and each task's log stay in OUTDIR.
set -euo pipefail
if [ $# -lt 4 ]; then
  sed -n '2,17p' "$0" >&2
  exit 2
fi
scene=$(realpath "$1"); spp=$2; parts=$3; out=$4; shift 4
case "$spp$parts" in *[!0-9]*) echo "render-array.sh: SPP and PARTS are positive integers" >&2; exit 2;; esac
if [ "$parts" -lt 1 ] || [ "$spp" -lt "$parts" ]; then
  echo "render-array.sh: need 1 <= PARTS <= SPP" >&2
  exit 2
fi
caustica=$(command -v "${CAUSTICA:-caustica}") || { echo "render-array.sh: no caustica binary (set CAUSTICA)" >&2; exit 2; }
mkdir -p "$out"
out=$(realpath "$out")
name=$(basename "$scene" .toml)
extra=$(printf ' %q' "$@")

# The parts: each task's range comes from SLURM_ARRAY_TASK_ID.
part_job=$(sbatch --parsable --job-name="caustica-$name" --array="0-$((parts - 1))" \
  --output="$out/part_%a.log" ${SBATCH_ARGS:-} --wrap "
k=\$SLURM_ARRAY_TASK_ID
exec $(printf %q "$caustica") render $(printf %q "$scene") $extra --quiet \
  --samples \$((k * $spp / $parts))..\$(((k + 1) * $spp / $parts)) \
  --state-out $(printf %q "$out")/part_\$k.state")

# The merge, once every part succeeded.
wait_flag=""
[ "${WAIT:-0}" = 1 ] && wait_flag="--wait"
merge_job=$(sbatch --parsable $wait_flag --job-name="caustica-$name-merge" --dependency="afterok:$part_job" \
  --output="$out/merge.log" --wrap "
exec $(printf %q "$caustica") merge $(printf %q "$out")/part_*.state \
  -o $(printf %q "$out/$name.exr") -o $(printf %q "$out/$name.png")") || status=$?
echo "parts: job $part_job ($parts tasks), merge: job ${merge_job%%;*} -> $out/$name.exr, $out/$name.png"
exit "${status:-0}"
