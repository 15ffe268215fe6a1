#include "raytracer/scene/texture.h"

#include <cmath>

#include "raytracer/image/image.h"

namespace rt {

namespace {

// Wraps a coordinate into [0, 1): negative values and 1.0 itself included
// (s - floor(s) can round up to exactly 1 for tiny negative s).
Float wrapUnit(Float s) {
    if (!std::isfinite(s)) return 0;
    Float wrapped = s - std::floor(s);
    return wrapped < 1 ? wrapped : 0;
}

int wrapIndex(int i, int size) {
    int r = i % size;
    return r < 0 ? r + size : r;
}

}  // namespace

// SCENE_FORMAT.md, "Texture coordinates": texel centres sit at half-integer
// positions, v = 0 is the bottom row of the file.
Color Texture::sample(Float u, Float v, Float scaleU, Float scaleV) const {
    if (width <= 0 || height <= 0) return Color(0);
    Float s = wrapUnit(u * scaleU);
    Float t = wrapUnit(v * scaleV);
    Float x = s * Float(width) - Float(0.5);
    Float y = (1 - t) * Float(height) - Float(0.5);
    Float x0 = std::floor(x), y0 = std::floor(y);
    Float fx = x - x0, fy = y - y0;
    int ix0 = wrapIndex(int(x0), width), ix1 = wrapIndex(int(x0) + 1, width);
    int iy0 = wrapIndex(int(y0), height), iy1 = wrapIndex(int(y0) + 1, height);
    Color top = texel(ix0, iy0) * (1 - fx) + texel(ix1, iy0) * fx;
    Color bottom = texel(ix0, iy1) * (1 - fx) + texel(ix1, iy1) * fx;
    return top * (1 - fy) + bottom * fy;
}

Texture loadTexture(const std::string &path) {
    RgbImage image = readImage(path);
    Texture texture;
    texture.width = image.width;
    texture.height = image.height;
    texture.texels.resize(size_t(image.width) * size_t(image.height));
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            texture.texels[size_t(y) * size_t(image.width) + size_t(x)] =
                Color(image.at(x, y, 0), image.at(x, y, 1), image.at(x, y, 2));
    return texture;
}

}  // namespace rt
