// The film: what every way of splitting a render produces and merges.
// Threads, MPI ranks, farm parts and checkpoints all hand over finished
// tiles. A tile's pixels are taken, every sample of them in sample order,
// by one worker, so a pixel's value never depends on who rendered it:
// merging films is placing tiles, and the merged film is bit for bit the
// one a single process renders.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "raytracer/image/image.h"

namespace rt {

// Tile t of a width x height image cut into size x size tiles, row by row.
struct TileBounds {
    int x0, y0, x1, y1;
    int pixelCount() const { return (x1 - x0) * (y1 - y0); }
};

class TileGrid {
public:
    TileGrid() = default;
    TileGrid(int width, int height, int tileSize);
    int width() const { return width_; }
    int height() const { return height_; }
    int tileSize() const { return tileSize_; }
    int tileCount() const { return columns_ * rows_; }
    TileBounds tile(int index) const;

private:
    int width_ = 0, height_ = 0, tileSize_ = 16, columns_ = 0, rows_ = 0;
};

// Per pixel: the linear RGB mean of its samples and how many it took; per
// tile: whether it is finished. Tiles not finished are zero.
class Film {
public:
    Film() = default;
    explicit Film(const TileGrid &grid);

    const TileGrid &grid() const { return grid_; }
    int width() const { return grid_.width(); }
    int height() const { return grid_.height(); }

    // Stores a finished tile: `rgb` 3 floats and `samples` one count per
    // pixel, rows of the tile's width. Tiles may be stored from several
    // threads at once as long as each is stored by one.
    void setTile(int index, const float *rgb, const uint32_t *samples);
    bool hasTile(int index) const { return finished_[size_t(index)] != 0; }
    int finishedTiles() const;
    bool complete() const { return finishedTiles() == grid_.tileCount(); }
    // Copies the finished tiles of `other` (same grid) into this film.
    // Returns the index of the first tile both have, or -1.
    int merge(const Film &other);

    // Row-major over the whole image, 3 floats / 1 count per pixel.
    std::vector<float> &rgb() { return rgb_; }
    const std::vector<float> &rgb() const { return rgb_; }
    std::vector<uint32_t> &samples() { return samples_; }
    const std::vector<uint32_t> &samples() const { return samples_; }
    std::vector<uint8_t> &finished() { return finished_; }
    const std::vector<uint8_t> &finished() const { return finished_; }

    RgbImage image() const;
    uint64_t totalSamples() const;

private:
    TileGrid grid_;
    std::vector<float> rgb_;
    std::vector<uint32_t> samples_;
    std::vector<uint8_t> finished_;
};

// "0-15,17,20-31": the finished tiles, for headers and messages.
std::string describeTiles(const std::vector<uint8_t> &finished);
// Parses describeTiles() output into flags for `count` tiles; false when
// the text is malformed or names a tile out of range.
bool parseTiles(const std::string &text, int count, std::vector<uint8_t> *finished);

}  // namespace rt
