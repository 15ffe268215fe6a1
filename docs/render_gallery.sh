#!/usr/bin/env bash
# Renders every scene in jsons/ and writes 480-pixel-wide PNG previews to
# docs/images/ for the README. Needs a build (make build) and ImageMagick.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
samples=${SAMPLES:-9}
mkdir -p "$root/output/gallery" "$root/docs/images"
for scene in "$root"/jsons/*.json; do
    name=$(basename "$scene" .json)
    "$root/$build/raytracer" "$scene" "$samples" "$root/output/gallery/$name.png" --quiet
    convert "$root/output/gallery/$name.png" -resize '480x>' "$root/docs/images/$name.png"
    echo "docs/images/$name.png"
done
