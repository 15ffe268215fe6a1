#!/usr/bin/env bash
# Independent check of the TestSuite: every scene without area lights (whose
# jittered penumbrae differ from any other sampler at 1 sample) or meshes is rendered
# by the float64 Python reference written from SCENE_FORMAT.md alone, and by
# raytracer, and the two must pass the coursework comparison.
#   check_testsuite.sh RAYTRACER IMGDIFF
set -u
raytracer=$1
imgdiff=$2
here=$(cd "$(dirname "$0")" && pwd)
suite="$here/../../TestSuite"
if ! command -v python3 >/dev/null 2>&1; then
    echo "check_testsuite: python3 not installed; skipped"
    exit 0
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failed=0 passed=0
for scene in "$suite"/*.json; do
    name=$(basename "$scene" .json)
    if grep -q '"mesh"' "$scene"; then
        echo "$name: skipped (meshes: the reference renders primitives only)"
        continue
    fi
    if grep -q '"arealight"' "$scene"; then
        echo "$name: skipped (area light: jittered penumbrae)"
        continue
    fi
    python3 "$here/phong_reference.py" "$scene" "$work/$name.ref.ppm" || { echo "$name: reference failed"; failed=$((failed+1)); continue; }
    "$raytracer" "$scene" 1 "$work/$name.ppm" --quiet || { echo "$name: raytracer failed"; failed=$((failed+1)); continue; }
    if figures=$("$imgdiff" "$work/$name.ppm" "$work/$name.ref.ppm" --coursework); then
        passed=$((passed+1))
    else
        failed=$((failed+1))
    fi
    echo "$name: $figures"
done
echo "independent reference: $passed passed, $failed failed"
[ $failed -eq 0 ]
