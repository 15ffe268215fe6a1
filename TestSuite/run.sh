#!/usr/bin/env bash
# Renders every TestSuite scene at 1 sample per pixel to PNG and PPM under
# output/testsuite/, compares each with its committed reference NAME.ppm by
# the coursework test (>= 99% within 2/255, <= 0.1% outside the 3x3 range),
# and prints one line per scene. Exit status 1 if any scene fails.
set -u
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
out="$root/output/testsuite"
mkdir -p "$out"
raytracer="$root/$build/raytracer"
imgdiff="$root/$build/imgdiff"
failed=0 passed=0
printf '%-24s %-6s %-48s %s\n' scene result comparison seconds
for scene in "$here"/*.json; do
    name=$(basename "$scene" .json)
    reference="$here/$name.ppm"
    start=$(date +%s.%N)
    if ! "$raytracer" "$scene" 1 "$out/$name.ppm" --quiet; then
        printf '%-24s %-6s %s\n' "$name" FAIL "render failed"
        failed=$((failed + 1))
        continue
    fi
    seconds=$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { printf "%.2f", e - s }')
    "$raytracer" "$scene" 1 "$out/$name.png" --quiet
    if [ ! -f "$reference" ]; then
        printf '%-24s %-6s %-48s %s\n' "$name" SKIP "no reference $name.ppm" "$seconds"
        continue
    fi
    figures=$("$imgdiff" "$out/$name.ppm" "$reference" --coursework)
    status=$?
    result=PASS
    if [ $status -ne 0 ]; then result=FAIL; failed=$((failed + 1)); else passed=$((passed + 1)); fi
    figures=${figures% PASS}
    printf '%-24s %-6s %-48s %s\n' "$name" "$result" "${figures% FAIL}" "$seconds"
done
echo "testsuite: $passed passed, $failed failed (images in output/testsuite/)"
[ $failed -eq 0 ]
