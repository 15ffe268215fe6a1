#!/usr/bin/env bash
# Ray-throughput benchmark on the standard meshes: the displaced spheres of
# about 200k and 1.5M triangles (generated into BUILD_DIR/bench-meshes/ on
# first use) and ../shared/models/{bunny,teapot}.obj when present. Prints
# each mesh's name=value lines from ray_bench and, when it was built (CMake
# found Embree 3), from embree_bench, then the ratios ours / Embree.
#   bash tests/bench/meshes.sh [BUILD_DIR]
set -u
build=${1:-build}
root=$(cd "$(dirname "$0")/../.." && pwd)
case "$build" in /*) dir="$build" ;; *) dir="$root/$build" ;; esac
bench="$dir/tests/bench"
meshes="$dir/bench-meshes"

if [ ! -x "$bench/ray_bench" ] || [ ! -x "$bench/make_sphere_mesh" ]; then
    echo "meshes.sh: build $bench/ray_bench and make_sphere_mesh first" >&2
    exit 1
fi
mkdir -p "$meshes"
for spec in 200k:200000 1500k:1500000; do
    name=${spec%%:*} count=${spec#*:}
    [ -s "$meshes/sphere_$name.obj" ] || "$bench/make_sphere_mesh" "$count" "$meshes/sphere_$name.obj" || exit 1
done

list=()
shared="$root/../shared/models"
if [ -d "$shared" ]; then
    for m in bunny teapot; do
        if [ -f "$shared/$m.obj" ]; then list+=("$shared/$m.obj"); else echo "meshes.sh: $shared/$m.obj not present, skipped"; fi
    done
else
    echo "meshes.sh: ../shared/models not present; bunny and teapot skipped"
fi
list+=("$meshes/sphere_200k.obj" "$meshes/sphere_1500k.obj")

value() { sed -n "s/^$1=//p" <<<"$2"; }
for mesh in "${list[@]}"; do
    echo "== $(basename "$mesh") =="
    ours=$("$bench/ray_bench" "$mesh") || { echo "ray_bench failed on $mesh"; continue; }
    if [ -x "$bench/embree_bench" ]; then
        theirs=$("$bench/embree_bench" "$mesh") || theirs=""
        printf '%-22s %10s %10s %7s\n' name ours embree ratio
        while IFS='=' read -r key ourValue; do
            theirValue=$(value "$key" "$theirs")
            ratio=$(awk -v a="$ourValue" -v b="$theirValue" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "-" }')
            printf '%-22s %10s %10s %7s\n' "$key" "$ourValue" "${theirValue:--}" "$ratio"
        done <<<"$ours"
    else
        echo "$ours"
    fi
done
