#!/bin/bash
# Render one part of a scene: array task K of N writes $OUT/part-K.exr.
#
#   sbatch --array=1-16 --cpus-per-task=4 render-array.sbatch        # 16 parts
#   sbatch --array=1-16 --export=ALL,SCENE=jsons/showcase.json,SPP=256 render-array.sbatch
#
# submit.sh submits this array plus merge.sbatch (after all parts succeed);
# use that unless you want to drive the steps yourself. Every variable
# below can be set in the environment (sbatch passes it on, --export=ALL is
# its default) or with --export=ALL,NAME=value. Relative paths are relative to
# the directory sbatch was run from; the cluster nodes must see the same files
# (shared file system) at the same paths.
#
# Try it on one machine: `make test-cluster` (as root) starts a private
# one-node Slurm on 127.0.0.1 and runs exactly these scripts; the slurm.conf it
# writes (tests/cluster/run.sh) is a template for your own single-box set-up.
#
#SBATCH --job-name=rt-part
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%A_%a.out

set -euo pipefail

RAYTRACER=${RAYTRACER:-raytracer}           # the binary (a path, or a name on PATH)
SCENE=${SCENE:-jsons/showcase.json}         # scene file
SPP=${SPP:-64}                              # samples per pixel of the final image
OUT=${OUT:-farm-out}                        # where part-K.exr (and final.png) go
SEED=${SEED:-}                              # --seed S; empty: the binary's default
EXTRA_ARGS=${EXTRA_ARGS:-}                  # more render options, word-split (e.g. "--sampler stratified")
# Parts in all. Default: the array's size, right for --array=1-N. Set PARTS=N
# when re-running only some tasks (e.g. --array=3,7 after two failed).
PARTS=${PARTS:-}

die() { echo "render-array.sbatch: error: $*" >&2; exit 1; }

[[ -n ${SLURM_ARRAY_TASK_ID:-} ]] || die "not an array task: submit with sbatch --array=1-N"
if [[ -z $PARTS ]]; then
    [[ ${SLURM_ARRAY_TASK_MIN:-} == 1 && ${SLURM_ARRAY_TASK_MAX:-} == "${SLURM_ARRAY_TASK_COUNT:-}" ]] ||
        die "array is not 1-N (min ${SLURM_ARRAY_TASK_MIN:-?}, max ${SLURM_ARRAY_TASK_MAX:-?}, count ${SLURM_ARRAY_TASK_COUNT:-?}): set PARTS=N"
    PARTS=$SLURM_ARRAY_TASK_COUNT
fi
K=$SLURM_ARRAY_TASK_ID
N=$PARTS
[[ $N =~ ^[1-9][0-9]*$ ]] || die "PARTS must be a positive integer, not '$N'"
(( K >= 1 && K <= N )) || die "task $K is outside parts 1..$N (the array must be 1-based)"

THREADS=${SLURM_CPUS_PER_TASK:-1}           # --cpus-per-task becomes --threads

command -v "$RAYTRACER" >/dev/null 2>&1 || die "raytracer binary not found: $RAYTRACER (set RAYTRACER)"
[[ -r $SCENE ]] || die "scene not readable: $SCENE (cwd $(pwd))"
mkdir -p "$OUT"

args=("$SCENE" "$SPP")
final="$OUT/part-$K.exr"
tmp="$OUT/.part-$K.$$.exr"                  # rename when complete: a part-K.exr is never half written
args+=("$tmp" --part "$K/$N" --threads "$THREADS")
[[ -n $SEED ]] && args+=(--seed "$SEED")
# shellcheck disable=SC2206
[[ -n $EXTRA_ARGS ]] && args+=($EXTRA_ARGS)

echo "part $K/$N of $SCENE at $SPP spp, $THREADS threads on $(hostname) -> $final"
trap 'rm -f "$tmp"' EXIT
"$RAYTRACER" "${args[@]}" --quiet
mv -f "$tmp" "$final"
trap - EXIT
echo "part $K/$N done"
