#!/usr/bin/env bash
# The exact commands that made the Mitsuba 3 references of our own scenes in
# pathtracing/ (emissive_spheres, many_lights, lamp_room, rough_glass,
# rough_glass_furnace) and their manifest.json entries. Not run by the tests.
#
#   bash tests/references/make_references.sh [SCENE...]     (default: all five)
#
# Needs Mitsuba 3.9.1 (`pip install mitsuba==3.9.1 numpy Pillow`), the LLVM
# shared library for the llvm_ad_rgb variant (Debian 12: `apt-get install
# libllvm19`), and the converter ../shared/tools/mitsuba/to_mitsuba.py, which
# is run from there, never copied (MITSUBA_TOOLS overrides its folder).
#
# Per scene: python3 make_scenes.py wrote SCENE.json; then
#   1. the reference: REF_SPP paths per pixel, seed 1000, sampler independent,
#      box filter (to_mitsuba.py's film), -> pathtracing/SCENE.pfm + .png,
#      one line appended to pathtracing/render_log.txt;
#   2. Mitsuba's own 64 and 256 spp renders, seeds 1-4, with the independent
#      sampler (the thresholds) and the stratified one (for comparison);
#   3. make_manifest.py scores 2. against 1. and writes the scene's entry.
# Renders run under `nice -n 15` (the machine is shared).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
pt="$here/pathtracing"
tools=${MITSUBA_TOOLS:-$here/../../../shared/tools/mitsuba}
export DRJIT_LIBLLVM_PATH=${DRJIT_LIBLLVM_PATH:-/usr/lib/x86_64-linux-gnu/libLLVM-19.so}
work=${WORK:-$(mktemp -d)}
mkdir -p "$work"
[ -f "$tools/to_mitsuba.py" ] || { echo "make_references: $tools/to_mitsuba.py not found (set MITSUBA_TOOLS)" >&2; exit 2; }

ref_spp() {  # the reference's paths per pixel: each at most ~8 minutes on 2 shared cores
    case $1 in
        emissive_spheres) echo 8192 ;;
        many_lights) echo 8192 ;;
        lamp_room) echo 8192 ;;
        rough_glass) echo 8192 ;;
        rough_glass_furnace) echo 16384 ;;
        *) echo "make_references: unknown scene $1" >&2; return 1 ;;
    esac
}

mitsuba() {  # scene spp seed sampler out [extra to_mitsuba options]
    local scene=$1 spp=$2 seed=$3 sampler=$4 out=$5
    shift 5
    nice -n 15 python3 "$tools/to_mitsuba.py" "$pt/$scene.json" --variant llvm_ad_rgb \
        --sampler "$sampler" --spp "$spp" --seed "$seed" --out "$out" "$@"
}

scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(emissive_spheres many_lights lamp_room rough_glass rough_glass_furnace)
for scene in "${scenes[@]}"; do
    spp=$(ref_spp "$scene")
    start=$(date +%s)
    status=0
    mitsuba "$scene" "$spp" 1000 independent "$pt/$scene.pfm" 2> >(tee "$work/$scene.log" >&2) || status=$?
    seconds=$(($(date +%s) - start))
    echo "$scene: $spp spp, seed 1000, variant llvm_ad_rgb, $seconds s, exit $status" >> "$pt/render_log.txt"
    [ "$status" -eq 0 ] || exit "$status"
    for sampler in independent stratified; do
        for n in 64 256; do
            for seed in 1 2 3 4; do
                mitsuba "$scene" "$n" "$seed" "$sampler" "$work/${scene}_${sampler}_${n}_s${seed}.pfm" --quiet
            done
        done
    done
    python3 "$here/make_manifest.py" --work "$work" --spp "$spp" --seed 1000 "$scene"
done
echo "make_references: low-spp renders kept in $work"
