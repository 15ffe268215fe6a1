#!/bin/bash
# Merge the parts of render-array.sbatch into the final image:
#   raytracer merge OUT/part-*.exr -o OUT/final.png
# `raytracer merge` checks that the parts belong together and that none is
# missing, and writes the same bytes a one-process render would have.
#
#   sbatch --dependency=afterok:<array job id> merge.sbatch    # what submit.sh does
#
# Variables as in render-array.sbatch (environment or --export=ALL,NAME=value);
# FINAL picks the output (.png, .ppm, .pfm or .exr). To try it on one machine
# with everything on 127.0.0.1, see `make test-cluster` (tests/cluster/run.sh).
#
#SBATCH --job-name=rt-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%j.out

set -euo pipefail

RAYTRACER=${RAYTRACER:-raytracer}
OUT=${OUT:-farm-out}
FINAL=${FINAL:-$OUT/final.png}
PARTS=${PARTS:-}                            # if set: exactly this many part files expected

die() { echo "merge.sbatch: error: $*" >&2; exit 1; }

command -v "$RAYTRACER" >/dev/null 2>&1 || die "raytracer binary not found: $RAYTRACER (set RAYTRACER)"
shopt -s nullglob
# part-1, part-2, ..., part-10 (numeric order, not the glob's part-1, part-10, part-2)
mapfile -t parts < <(printf '%s\n' "$OUT"/part-*.exr | sort -V)
(( ${#parts[@]} > 0 )) || die "no parts in $OUT (expected $OUT/part-K.exr)"
[[ -z $PARTS || ${#parts[@]} == "$PARTS" ]] || die "found ${#parts[@]} parts in $OUT, expected $PARTS"

echo "merging ${#parts[@]} parts -> $FINAL"
"$RAYTRACER" merge "${parts[@]}" -o "$FINAL"
echo "wrote $FINAL"
