// Image files in and out: PPM (P3/P6), PNG, PFM written; PPM, PFM, PNG,
// JPEG and EXR read (EXR is written by image/exr.h). Pixels are RGB, row 0 =
// the TOP row of the picture.
#pragma once

#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

namespace rt {

// Linear float RGB (also used for 8-bit images read back, as byte / maxval).
struct RgbImage {
    int width = 0;
    int height = 0;
    std::vector<float> pixels;  // 3 floats per pixel, row-major, top row first

    RgbImage() = default;
    RgbImage(int w, int h) : width(w), height(h), pixels(size_t(w) * size_t(h) * 3, 0.0f) {}
    float &at(int x, int y, int c) { return pixels[(size_t(y) * size_t(width) + size_t(x)) * 3 + size_t(c)]; }
    float at(int x, int y, int c) const { return pixels[(size_t(y) * size_t(width) + size_t(x)) * 3 + size_t(c)]; }
};

// An allocator whose resize() leaves new bytes uninitialised: the renderer
// writes every pixel of its output anyway, and zeroing a few MB first costs
// page faults on one thread (~2 ms for 1200x800).
template <typename T>
struct UninitializedAllocator : std::allocator<T> {
    template <typename U>
    struct rebind {
        using other = UninitializedAllocator<U>;
    };
    UninitializedAllocator() = default;
    template <typename U>
    UninitializedAllocator(const UninitializedAllocator<U> &) {}
    template <typename U>
    void construct(U *p) noexcept {
        ::new (static_cast<void *>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U *p, Args &&...args) {
        ::new (static_cast<void *>(p)) U(std::forward<Args>(args)...);
    }
};

// 8-bit RGB, row 0 = top: what PPM and PNG files hold.
struct Rgb8Image {
    int width = 0;
    int height = 0;
    std::vector<uint8_t, UninitializedAllocator<uint8_t>> pixels;  // 3 bytes per pixel
};

enum class ImageFormat { PPM, PNG, PFM, EXR };

// Format from the path's extension (.ppm, .png, .pfm, .exr, case-insensitive).
// Returns false for any other extension.
bool imageFormatFromPath(const std::string &path, ImageFormat *format);

// Writers. Each throws InputError("PATH: reason") when the file cannot be
// written. `ascii` selects P3 instead of P6.
void writePPM(const std::string &path, const Rgb8Image &image, bool ascii);
void writePNG(const std::string &path, const Rgb8Image &image);
// Little-endian PFM ("PF", scale -1), rows stored bottom first as the PFM
// format requires.
void writePFM(const std::string &path, const RgbImage &image);

// Reads any supported file (by content for PPM/PFM and EXR, stb_image for
// PNG/JPEG). 8-bit images come back as byte / maxval; EXR gives its R, G, B
// channels (half or float), or Y as grey. Throws InputError naming the file
// (and, for a malformed P3, the line).
RgbImage readImage(const std::string &path);

}  // namespace rt
