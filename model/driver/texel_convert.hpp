#pragma once

// GL client pixel data (format, type, GL_UNPACK_ALIGNMENT) to the GPU's
// texel formats, and GL render-buffer formats to surface formats.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "gcs/formats.hpp"

namespace gpusim::driver {

// The GPU format a glTexImage2D(format, type) upload is stored in, or nullopt
// when the combination is not one the driver supports.
std::optional<gcs::Format> texture_format(uint32_t format, uint32_t type);

// Bytes one pixel takes in client memory, 0 for an unknown combination.
uint32_t client_pixel_bytes(uint32_t format, uint32_t type);

// Bytes a width x height image takes in client memory with this alignment.
uint64_t client_image_bytes(uint32_t format, uint32_t type, uint32_t width, uint32_t height,
                            uint32_t unpack_alignment);

// Converts a client image to tightly packed texels of `to`, rows in GL order
// (row 0 is the bottom of the image). `src` must hold client_image_bytes().
std::vector<uint8_t> convert_image(uint32_t format, uint32_t type, gcs::Format to, uint32_t width,
                                   uint32_t height, uint32_t unpack_alignment,
                                   std::span<const uint8_t> src);

// glRenderbufferStorage's internal format to a surface format.
// `desktop`: also the base internal formats (GL_RGBA, GL_DEPTH_COMPONENT, ...).
std::optional<gcs::Format> renderbuffer_format(uint32_t internalformat, bool desktop = false);

// A compressed internal format (S3TC, RGTC, BPTC, ETC2 / EAC, ETC1) to the
// block format the GPU stores it in, or nullopt for any other.
std::optional<gcs::Format> compressed_format(uint32_t internalformat);

// Bytes a width x height image of a compressed format takes: its blocks,
// whole ones at the right and top edges.
uint64_t compressed_image_bytes(gcs::Format f, uint64_t width, uint64_t height);

}  // namespace gpusim::driver
