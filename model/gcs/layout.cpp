#include "gcs/layout.hpp"

#include <bit>

#include "common/error.hpp"

namespace gpusim::gcs {

bool valid_tile_shape(TileShape t) {
    return t.w >= 1 && t.h >= 1 && t.w <= 256 && t.h <= 256 && std::has_single_bit(t.w) &&
           std::has_single_bit(t.h);
}

SurfaceLayout::SurfaceLayout(uint32_t w, uint32_t h, uint32_t b, TileShape t)
    : width(w), height(h), bpp(b), tile(t) {
    if (!valid_tile_shape(t))
        fail("tile shape {}x{} is not a power of two between 1 and 256", t.w, t.h);
    tiles_x = (w + t.w - 1) / t.w;
    tiles_y = (h + t.h - 1) / t.h;
    tile_bytes = uint32_t(t.w) * t.h * b;
    shift_x = static_cast<uint32_t>(std::countr_zero(static_cast<unsigned>(t.w)));
    shift_y = static_cast<uint32_t>(std::countr_zero(static_cast<unsigned>(t.h)));
}

}  // namespace gpusim::gcs
