#pragma once

// IEEE 754 binary16 ("half") conversions, for texel formats (RGBA16F) and
// the shader cores' packHalf2x16 / unpackHalf2x16. float_to_half rounds to
// nearest, ties to even; overflow gives infinity and NaN stays a NaN.

#include <cstdint>

namespace gpusim {

float half_to_float(uint16_t h);
uint16_t float_to_half(float f);

}  // namespace gpusim
