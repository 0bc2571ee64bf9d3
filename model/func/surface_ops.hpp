#pragma once

// The copy engine: texel uploads into tiled surfaces, surface-to-surface
// copies with format conversion, scaling (nearest or linear) and multisample
// resolves, mipmap generation, and reading a frame out for display.

#include "func/memory.hpp"
#include "func/png.hpp"
#include "gcs/packets.hpp"

namespace gpusim::func {

void write_surface(GpuMemory& mem, const gcs::WriteSurfacePkt& p);
void copy_surface(GpuMemory& mem, const gcs::CopySurfacePkt& p);
// Fills levels 1 .. levels-1 of every face from level 0, each level a
// linear-filtered halving of the one above, as a blit-based mipmap
// generator computes it (exactly the 2x2 average for even sizes).
void generate_mipmaps(GpuMemory& mem, const gcs::TextureDesc& d);
// The colour surface as displayed: rows top to bottom, a multisample
// surface resolved (each pixel the average of its samples).
Image read_frame(const GpuMemory& mem, const gcs::SurfaceDesc& s);

}  // namespace gpusim::func
