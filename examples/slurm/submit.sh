#!/bin/bash
# Submit a farm render: an array of N part jobs, then the merge, which starts
# only after every part succeeded (--dependency=afterok:<array job id>).
#
#   examples/slurm/submit.sh SCENE.json SPP [N]      # N parts, default 16
#
# Settings come from the environment (defaults in brackets):
#   RAYTRACER  binary                         [raytracer on PATH]
#   OUT        output dir: part-K.exr, final.png, logs/   [farm-out]
#   CPUS       --cpus-per-task of each part = its --threads   [1]
#   SEED       --seed S                       [binary's default]
#   FINAL      merged image                   [$OUT/final.png]
#   EXTRA_ARGS more render options            []
#   SBATCH_ARGS extra sbatch options for both jobs, e.g. "--partition=big --time=1:00:00"
#
# Prints ARRAY_JOB_ID=... and MERGE_JOB_ID=... on stdout (eval-able).
# Paths are made absolute, so the jobs find them whatever their working dir;
# the nodes need a shared file system holding them.
#
# On one machine: `make test-cluster` (as root) runs this script against a
# private single-node Slurm whose daemons and munge listen only on 127.0.0.1;
# tests/cluster/run.sh shows the slurm.conf (SlurmctldHost=localhost(127.0.0.1),
# NodeAddr=127.0.0.1, CommunicationParameters=NoCtldInAddrAny,NoInAddrAny) and
# how it starts munged, slurmctld -D and slurmd -D with SLURM_CONF.
set -euo pipefail

die() { echo "submit.sh: error: $*" >&2; exit 1; }

[[ $# -ge 2 && $# -le 3 ]] || die "usage: submit.sh SCENE.json SPP [PARTS]"
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
abs() { case $1 in /*) printf '%s\n' "$1" ;; *) printf '%s\n' "$PWD/$1" ;; esac; }

SCENE=$(abs "$1")
SPP=$2
PARTS=${3:-16}
OUT=$(abs "${OUT:-farm-out}")
CPUS=${CPUS:-1}
RAYTRACER=${RAYTRACER:-raytracer}
[[ $RAYTRACER == */* ]] && RAYTRACER=$(abs "$RAYTRACER")
FINAL=$(abs "${FINAL:-$OUT/final.png}")
SBATCH_ARGS=${SBATCH_ARGS:-}

[[ -r $SCENE ]] || die "scene not readable: $SCENE"
[[ $SPP =~ ^[1-9][0-9]*$ ]] || die "SPP must be a positive integer, not '$SPP'"
[[ $PARTS =~ ^[1-9][0-9]*$ ]] || die "PARTS must be a positive integer, not '$PARTS'"
[[ $CPUS =~ ^[1-9][0-9]*$ ]] || die "CPUS must be a positive integer, not '$CPUS'"
command -v sbatch >/dev/null 2>&1 || die "sbatch not found (is Slurm installed and SLURM_CONF set?)"
command -v "$RAYTRACER" >/dev/null 2>&1 || die "raytracer binary not found: $RAYTRACER (set RAYTRACER)"

mkdir -p "$OUT/logs"     # Slurm does not create the directories of --output files
if compgen -G "$OUT/part-*.exr" >/dev/null; then
    die "$OUT already holds part-*.exr files from an earlier render: remove them or pick another OUT"
fi

export RAYTRACER SCENE SPP PARTS OUT FINAL
export SEED=${SEED:-} EXTRA_ARGS=${EXTRA_ARGS:-}

# shellcheck disable=SC2086
array_id=$(sbatch --parsable --export=ALL $SBATCH_ARGS \
    --array="1-$PARTS" --cpus-per-task="$CPUS" \
    --output="$OUT/logs/part-%a.out" \
    "$here/render-array.sbatch") || die "sbatch of the part array failed"
array_id=${array_id%%;*}  # --parsable prints "jobid[;cluster]"

# --kill-on-invalid-dep: if a part fails, the merge is cancelled instead of
# pending forever with DependencyNeverSatisfied.
# shellcheck disable=SC2086
merge_id=$(sbatch --parsable --export=ALL $SBATCH_ARGS \
    --dependency="afterok:$array_id" --kill-on-invalid-dep=yes \
    --output="$OUT/logs/merge.out" \
    "$here/merge.sbatch") || die "sbatch of the merge failed (array job $array_id is queued: scancel $array_id)"
merge_id=${merge_id%%;*}

echo "submitted $PARTS parts of $SCENE at $SPP spp as array job $array_id, merge job $merge_id -> $FINAL" >&2
echo "ARRAY_JOB_ID=$array_id"
echo "MERGE_JOB_ID=$merge_id"
