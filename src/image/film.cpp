#include "raytracer/image/film.h"

#include <algorithm>
#include <cstdlib>

namespace rt {

TileGrid::TileGrid(int width, int height, int tileSize)
    : width_(width),
      height_(height),
      tileSize_(std::max(tileSize, 1)),
      columns_((width + tileSize_ - 1) / tileSize_),
      rows_((height + tileSize_ - 1) / tileSize_) {}

TileBounds TileGrid::tile(int index) const {
    int x = (index % columns_) * tileSize_, y = (index / columns_) * tileSize_;
    return {x, y, std::min(x + tileSize_, width_), std::min(y + tileSize_, height_)};
}

Film::Film(const TileGrid &grid)
    : grid_(grid),
      rgb_(size_t(grid.width()) * size_t(grid.height()) * 3, 0.0f),
      samples_(size_t(grid.width()) * size_t(grid.height()), 0),
      finished_(size_t(grid.tileCount()), 0) {}

void Film::setTile(int index, const float *rgb, const uint32_t *samples) {
    const TileBounds b = grid_.tile(index);
    const size_t tileWidth = size_t(b.x1 - b.x0), width = size_t(grid_.width());
    for (int y = b.y0; y < b.y1; ++y) {
        size_t row = size_t(y - b.y0) * tileWidth, at = size_t(y) * width + size_t(b.x0);
        std::copy(rgb + row * 3, rgb + (row + tileWidth) * 3, rgb_.begin() + ptrdiff_t(at * 3));
        std::copy(samples + row, samples + row + tileWidth, samples_.begin() + ptrdiff_t(at));
    }
    finished_[size_t(index)] = 1;
}

int Film::finishedTiles() const { return int(std::count(finished_.begin(), finished_.end(), uint8_t(1))); }

int Film::merge(const Film &other) {
    int overlap = -1;
    const size_t width = size_t(grid_.width());
    for (int t = 0; t < grid_.tileCount(); ++t) {
        if (!other.hasTile(t)) continue;
        if (hasTile(t) && overlap < 0) overlap = t;
        const TileBounds b = grid_.tile(t);
        for (int y = b.y0; y < b.y1; ++y) {
            size_t from = size_t(y) * width + size_t(b.x0), to = size_t(y) * width + size_t(b.x1);
            std::copy(other.rgb_.begin() + ptrdiff_t(from * 3), other.rgb_.begin() + ptrdiff_t(to * 3),
                      rgb_.begin() + ptrdiff_t(from * 3));
            std::copy(other.samples_.begin() + ptrdiff_t(from), other.samples_.begin() + ptrdiff_t(to),
                      samples_.begin() + ptrdiff_t(from));
        }
        finished_[size_t(t)] = 1;
    }
    return overlap;
}

RgbImage Film::image() const {
    RgbImage image;
    image.width = grid_.width();
    image.height = grid_.height();
    image.pixels = rgb_;
    return image;
}

uint64_t Film::totalSamples() const {
    uint64_t total = 0;
    for (uint32_t s : samples_) total += s;
    return total;
}

std::string describeTiles(const std::vector<uint8_t> &finished) {
    std::string text;
    const int count = int(finished.size());
    for (int t = 0; t < count;) {
        if (!finished[size_t(t)]) {
            ++t;
            continue;
        }
        int end = t;
        while (end + 1 < count && finished[size_t(end + 1)]) ++end;
        if (!text.empty()) text += ',';
        text += std::to_string(t);
        if (end > t) text += "-" + std::to_string(end);
        t = end + 1;
    }
    return text;
}

bool parseTiles(const std::string &text, int count, std::vector<uint8_t> *finished) {
    finished->assign(size_t(std::max(count, 0)), 0);
    size_t at = 0;
    auto number = [&](long *value) {
        if (at >= text.size() || text[at] < '0' || text[at] > '9') return false;
        char *end = nullptr;
        *value = std::strtol(text.c_str() + at, &end, 10);
        at = size_t(end - text.c_str());
        return *value < count;
    };
    while (at < text.size()) {
        long first = 0, last = 0;
        if (!number(&first)) return false;
        last = first;
        if (at < text.size() && text[at] == '-') {
            ++at;
            if (!number(&last) || last < first) return false;
        }
        for (long t = first; t <= last; ++t) (*finished)[size_t(t)] = 1;
        if (at < text.size() && text[at++] != ',') return false;
    }
    return true;
}

}  // namespace rt
