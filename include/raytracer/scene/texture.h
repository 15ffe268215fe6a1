// An RGB image sampled with the coursework's texture convention: (u, v) in
// texture space, v = 0 at the bottom row of the file, bilinear with wrap.
#pragma once

#include <string>
#include <vector>

#include "raytracer/core/math.h"

namespace rt {

struct Texture {
    int width = 0;
    int height = 0;
    // Row-major, row 0 = top row of the image file; values = byte / 255.
    std::vector<Color> texels;

    const Color &texel(int x, int y) const { return texels[size_t(y) * size_t(width) + size_t(x)]; }

    // s = u * scaleU, t = v * scaleV, wrapped into [0, 1); texel position
    // x = s W - 0.5, y = (1 - t) H - 0.5; bilinear between the four nearest
    // texels with wrap-around (SCENE_FORMAT.md, "Texture coordinates").
    Color sample(Float u, Float v, Float scaleU = 1, Float scaleV = 1) const;
};

// Reads PPM (P3, P6), PNG or JPEG into a Texture. Throws InputError naming the
// file (and the line, for a malformed P3).
Texture loadTexture(const std::string &path);

}  // namespace rt
