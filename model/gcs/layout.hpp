#pragma once

// The tiled layout every surface and texture level uses in GPU memory. A
// surface is cut into tiles of tile_w x tile_h texels (powers of two, a
// config parameter); tiles are stored row by row, and the texels inside a
// tile row by row too, so one tile is one contiguous run of bytes.

#include <algorithm>
#include <cstdint>

namespace gpusim::gcs {

struct TileShape {
    uint16_t w = 8;
    uint16_t h = 8;
    bool operator==(const TileShape&) const = default;
};

struct SurfaceLayout {
    uint32_t width = 0, height = 0;  // texels
    uint32_t bpp = 0;                // bytes per texel
    TileShape tile;
    uint32_t tiles_x = 0, tiles_y = 0;
    uint32_t tile_bytes = 0;
    uint32_t shift_x = 0, shift_y = 0;  // log2 of the tile shape

    SurfaceLayout() = default;
    SurfaceLayout(uint32_t width, uint32_t height, uint32_t bpp, TileShape tile);

    uint64_t size_bytes() const { return uint64_t(tiles_x) * tiles_y * tile_bytes; }
    uint64_t offset(uint32_t x, uint32_t y) const {
        const uint32_t tx = x >> shift_x, ty = y >> shift_y;
        const uint32_t ix = x & (tile.w - 1), iy = y & (tile.h - 1);
        return (uint64_t(ty) * tiles_x + tx) * tile_bytes + (uint64_t(iy) * tile.w + ix) * bpp;
    }
    // Calls fn(offset, x, y, n) for each run of n texels of row y, from x on,
    // that lie one after another in memory (one tile's row, or the part of it
    // inside the rectangle), covering [x0, x1) x [y0, y1) row by row.
    template <typename Fn>
    void runs(uint32_t x0, uint32_t y0, uint32_t x1, uint32_t y1, Fn&& fn) const {
        for (uint32_t y = y0; y < y1; ++y)
            for (uint32_t x = x0; x < x1;) {
                const uint32_t n = std::min(x1, (x | (tile.w - 1u)) + 1u) - x;
                fn(offset(x, y), x, y, n);
                x += n;
            }
    }
};

// Whether a tile shape is usable: powers of two from 1 to 256.
bool valid_tile_shape(TileShape t);

}  // namespace gpusim::gcs
