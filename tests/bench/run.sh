#!/usr/bin/env bash
# `make bench`: whole-render timings against the original program, timed in
# the same run when ../shared/baseline/ is present, then the ray-throughput
# benchmark. Our wall time is the median of nine runs (start-up and file
# writing included, each run to a new file), measured with bash's `time`.
#   make bench                 everything
#   make bench MESH=path.obj   only the ray benchmark on that mesh
set -u
build=${1:-build}
mesh=${2:-}
root=$(cd "$(dirname "$0")/../.." && pwd)
raytracer="$root/$build/raytracer"
raybench="$root/$build/tests/bench/ray_bench"

if [ -n "$mesh" ]; then
    exec "$raybench" "$mesh"
fi

# Median wall seconds of 9 runs of `raytracer SCENE SPP OUT --quiet`, each
# writing a new file in $out: overwriting the previous run's output would add
# the filesystem's work of freeing it (~2 ms for a 2.9 MB PPM on this VM,
# inside rename()), which is not the renderer's. Files are removed between
# runs, outside the timed span.
median_wall() {  # scene spp
    # bash's own `time` (no extra processes inside the timed span), in
    # seconds with three decimals; LC_ALL=C keeps the decimal point a point.
    local times=() TIMEFORMAT=%3R LC_ALL=C run
    for run in 1 2 3 4 5 6 7 8 9; do
        local seconds
        seconds=$( { time "$raytracer" "$1" "$2" "$out/run$run.ppm" --quiet >/dev/null 2>&1 || echo failed; } 2>&1 )
        rm -f "$out/run$run.ppm"
        case "$seconds" in *failed*) echo "failed: $raytracer $1 $2" >&2; return 1 ;; esac
        times+=("$seconds")
    done
    printf '%s\n' "${times[@]}" | sort -n | sed -n 5p
}

shared="$root/../shared/scenes/coursework"
baseline_binary="$root/../shared/baseline/seed-raytracer"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

# The original program (single-threaded, P3 output, progress on stdout),
# timed in this same run: median wall seconds of 3 runs, from the scene's
# folder since it reads paths relative to the current directory.
baseline_wall() {  # scene spp
    local times=() TIMEFORMAT=%3R LC_ALL=C run
    for run in 1 2 3; do
        local seconds
        seconds=$( { time (cd "$(dirname "$1")" && "$baseline_binary" "$(basename "$1")" "$2" "$out/base.ppm" \
                       >/dev/null 2>&1) || echo failed; } 2>&1 )
        rm -f "$out/base.ppm"
        case "$seconds" in *failed*) echo "failed: $baseline_binary $1 $2" >&2; return 1 ;; esac
        times+=("$seconds")
    done
    printf '%s\n' "${times[@]}" | sort -n | sed -n 2p
}

run_case() {  # name scene spp baseline-seconds
    local seconds
    seconds=$(median_wall "$2" "$3") || return
    printf '%-26s %8s %10s %10s %7.1fx\n' "$1" "$3" "$seconds" "$4" "$(awk -v b="$4" -v s="$seconds" 'BEGIN { print b / s }')"
}

if [ -d "$shared" ] && [ -x "$baseline_binary" ]; then
    # Issue 9's target: >= 10x the original at 16 spp on 2 threads.
    echo "== whole renders, 1200x800, $(nproc) threads against the original program (1 thread), same run =="
    printf '%-26s %8s %10s %10s %8s\n' scene spp seconds original speedup
    for case in "simple_phong 1" "mirror_image 1" "simple_phong 16" "mirror_image 16"; do
        set -- $case
        base=$(baseline_wall "$shared/$1.json" "$2") || continue
        run_case "$1" "$shared/$1.json" "$2" "$base"
    done
else
    # Without ../shared/ there is no original program to run: the figures
    # in the last column are the original's, measured once on the 2-core
    # development VM, and the ratio is context, not a same-run comparison.
    echo "bench: ../shared/ (the coursework scenes and the original program) not present;"
    echo "       our own jsons/ versions, against the original's figures from an earlier run"
    echo "== whole renders, 1200x800, $(nproc) hardware threads =="
    printf '%-26s %8s %10s %10s %8s\n' scene spp seconds quoted ratio
    run_case phong_basic "$root/jsons/phong_basic.json" 1 0.47
    run_case mirror_wall "$root/jsons/mirror_wall.json" 1 0.78
    run_case phong_basic "$root/jsons/phong_basic.json" 16 4.8
fi

echo
# The original reads meshes only through its own scene layout, so these
# two keep the figures it reached on the development VM (context only).
echo "== whole mesh renders (phong, 1 spp), against the original's figures from an earlier run =="
printf '%-26s %8s %10s %10s %8s\n' scene spp seconds quoted ratio
if [ -f "$root/../shared/models/bunny.obj" ]; then
    run_case "bunny_floor (1200x800)" "$root/tests/bench/scenes/bunny_floor.json" 1 1.34
else
    echo "bunny_floor: skipped (../shared/models/bunny.obj not present)"
fi
run_case "tabletop_3lights (1080p)" "$root/tests/bench/scenes/tabletop_3lights.json" 1 25.4

# The light BVH's cost: the same 100,000-triangle ceiling with 10 of its
# triangles emitting, then all 100,000 (same total power), and a room whose
# ceiling is only 10 triangles. Path tracing, 96x96, 16 spp, one thread;
# render time only (--timings), median of 9.
echo
echo "== light sampling cost: 10 against 100,000 emissive triangles (path tracing, 1 thread) =="
python3 "$root/tests/bench/make_light_grid.py" "$out" 100000 10 grid10 &&
python3 "$root/tests/bench/make_light_grid.py" "$out" 100000 100000 grid100k &&
python3 "$root/tests/bench/make_light_grid.py" "$out" 10 10 tiny10 || echo "light grid: generator failed"
render_ms() {  # scene: median render milliseconds of 9 runs
    local times=() run
    for run in 1 2 3 4 5 6 7 8 9; do
        times+=("$("$raytracer" "$1" 16 "$out/grid.pfm" --threads 1 --timings 2>&1 | sed -n 's/.*render \([0-9.]*\) ms.*/\1/p')")
    done
    printf '%s\n' "${times[@]}" | sort -n | sed -n 5p
}
if [ -f "$out/grid100k.json" ]; then
    small=$(render_ms "$out/tiny10.json"); few=$(render_ms "$out/grid10.json"); many=$(render_ms "$out/grid100k.json")
    printf '%-44s %10s ms\n' "10 triangles, all emitting" "$small" "100k triangles, 10 emitting" "$few" "100k triangles, all emitting" "$many"
    printf '%-44s %10s\n' "ratio 100k emitting / 10 emitting" "$(awk -v a="$many" -v b="$few" 'BEGIN { printf "%.2fx", a / b }')"
fi

if [ -x "$raybench" ] && [ -f "$root/tests/bench/meshes.sh" ]; then
    bash "$root/tests/bench/meshes.sh" "$build"
fi
