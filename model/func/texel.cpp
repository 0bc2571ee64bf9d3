#include "func/texel.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace gpusim::func {

using gcs::Format;

namespace {

inline uint16_t ld16(const uint8_t* p) {
    uint16_t v;
    std::memcpy(&v, p, 2);
    return v;
}
inline uint32_t ld32(const uint8_t* p) {
    uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
}
inline void st16(uint8_t* p, uint16_t v) {
    std::memcpy(p, &v, 2);
}
inline void st32(uint8_t* p, uint32_t v) {
    std::memcpy(p, &v, 4);
}

float uf11(uint32_t v, int mbits) {
    // Unsigned small floats (R11G11B10F): 5-bit exponent, mbits mantissa.
    uint32_t e = v >> mbits, m = v & ((1u << mbits) - 1);
    if (e == 0) return std::ldexp(static_cast<float>(m), -14 - mbits);
    if (e == 31) return m ? NAN : INFINITY;
    return std::ldexp(1.0f + static_cast<float>(m) / static_cast<float>(1u << mbits),
                      static_cast<int>(e) - 15);
}
uint32_t to_uf(float f, int mbits) {
    if (std::isnan(f)) return (31u << mbits) | 1u;
    if (!(f > 0.0f)) return 0;
    uint16_t h = float_to_half(f);  // 5-bit exponent, 10-bit mantissa
    uint32_t e = (h >> 10) & 31, m = h & 1023;
    return (e << mbits) | (m >> (10 - mbits));
}

}  // namespace

RGBA decode(Format f, const uint8_t* p) {
    switch (f) {
        case Format::RGBA8:
        case Format::SRGBA8:  // the stored values; see srgb_to_linear
            return {unorm_of(p[0], 255), unorm_of(p[1], 255), unorm_of(p[2], 255),
                    unorm_of(p[3], 255)};
        case Format::RGBX8:
            return {unorm_of(p[0], 255), unorm_of(p[1], 255), unorm_of(p[2], 255), 1.0f};
        case Format::BGRA8:
            return {unorm_of(p[2], 255), unorm_of(p[1], 255), unorm_of(p[0], 255),
                    unorm_of(p[3], 255)};
        case Format::RGB565: {
            uint16_t v = ld16(p);
            return {unorm_of(v >> 11, 31), unorm_of((v >> 5) & 63, 63), unorm_of(v & 31, 31), 1.0f};
        }
        case Format::RGBA4: {
            uint16_t v = ld16(p);
            return {unorm_of(v >> 12, 15), unorm_of((v >> 8) & 15, 15), unorm_of((v >> 4) & 15, 15),
                    unorm_of(v & 15, 15)};
        }
        case Format::RGB5A1: {
            uint16_t v = ld16(p);
            return {unorm_of(v >> 11, 31), unorm_of((v >> 6) & 31, 31), unorm_of((v >> 1) & 31, 31),
                    static_cast<float>(v & 1)};
        }
        case Format::LA8: {
            float l = unorm_of(p[0], 255);
            return {l, l, l, unorm_of(p[1], 255)};
        }
        case Format::L8: {
            float l = unorm_of(p[0], 255);
            return {l, l, l, 1.0f};
        }
        case Format::A8:
            return {0.0f, 0.0f, 0.0f, unorm_of(p[0], 255)};
        case Format::R8:
            return {unorm_of(p[0], 255), 0.0f, 0.0f, 1.0f};
        case Format::RG8:
            return {unorm_of(p[0], 255), unorm_of(p[1], 255), 0.0f, 1.0f};
        case Format::RGBA16_SNORM: {
            // GL 4.6 §2.3.5.1 (equation 2.2): max(c / 32767, -1).
            RGBA c;
            for (size_t i = 0; i < 4; ++i)
                c[i] = std::max(float(int16_t(ld16(p + 2 * i))) / 32767.0f, -1.0f);
            return c;
        }
        case Format::RGBA16F:
            return {half_to_float(ld16(p)), half_to_float(ld16(p + 2)), half_to_float(ld16(p + 4)),
                    half_to_float(ld16(p + 6))};
        case Format::RGBA32F: {
            RGBA c;
            std::memcpy(c.data(), p, 16);
            return c;
        }
        case Format::R11G11B10F: {
            uint32_t v = ld32(p);
            return {uf11(v & 0x7ff, 6), uf11((v >> 11) & 0x7ff, 6), uf11(v >> 22, 5), 1.0f};
        }
        case Format::D16:
        case Format::D24X8:
        case Format::D24S8:
        case Format::D32F: {
            float d = read_depth(f, p);
            return {d, d, d, 1.0f};
        }
        case Format::S8:
            return {static_cast<float>(p[0]), 0, 0, 1};
        default:
            return {0, 0, 0, 1};
    }
}

// GL 4.6 §8.24 (sRGB texture decode) and §17.3.7 (sRGB conversion).
float srgb_to_linear(float c) {
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}
float linear_to_srgb(float l) {
    if (!(l > 0.0f)) return 0.0f;
    if (l >= 1.0f) return 1.0f;
    return l < 0.0031308f ? 12.92f * l : 1.055f * std::pow(l, 1.0f / 2.4f) - 0.055f;
}

void encode(Format f, const RGBA& c, uint8_t* p) {
    switch (f) {
        case Format::SRGBA8:
        case Format::RGBA8:
            for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(to_unorm_of(c[size_t(i)], 255));
            return;
        case Format::RGBX8:
            for (int i = 0; i < 3; ++i) p[i] = static_cast<uint8_t>(to_unorm_of(c[size_t(i)], 255));
            p[3] = 255;
            return;
        case Format::R8:
            p[0] = static_cast<uint8_t>(to_unorm_of(c[0], 255));
            return;
        case Format::RG8:
            p[0] = static_cast<uint8_t>(to_unorm_of(c[0], 255));
            p[1] = static_cast<uint8_t>(to_unorm_of(c[1], 255));
            return;
        case Format::RGBA16_SNORM:
            // §2.3.5.2 (equation 2.4): round(clamp(f, -1, 1) * 32767).
            for (size_t i = 0; i < 4; ++i)
                st16(p + 2 * i,
                     uint16_t(int16_t(std::lrint(std::clamp(c[i], -1.0f, 1.0f) * 32767.0f))));
            return;
        case Format::BGRA8:
            p[0] = static_cast<uint8_t>(to_unorm_of(c[2], 255));
            p[1] = static_cast<uint8_t>(to_unorm_of(c[1], 255));
            p[2] = static_cast<uint8_t>(to_unorm_of(c[0], 255));
            p[3] = static_cast<uint8_t>(to_unorm_of(c[3], 255));
            return;
        case Format::RGB565:
            st16(p, static_cast<uint16_t>(to_unorm_of(c[0], 31) << 11 | to_unorm_of(c[1], 63) << 5 |
                                          to_unorm_of(c[2], 31)));
            return;
        case Format::RGBA4:
            st16(p, static_cast<uint16_t>(to_unorm_of(c[0], 15) << 12 | to_unorm_of(c[1], 15) << 8 |
                                          to_unorm_of(c[2], 15) << 4 | to_unorm_of(c[3], 15)));
            return;
        case Format::RGB5A1:
            st16(p, static_cast<uint16_t>(to_unorm_of(c[0], 31) << 11 | to_unorm_of(c[1], 31) << 6 |
                                          to_unorm_of(c[2], 31) << 1 | to_unorm_of(c[3], 1)));
            return;
        case Format::LA8:
            p[0] = static_cast<uint8_t>(to_unorm_of(c[0], 255));
            p[1] = static_cast<uint8_t>(to_unorm_of(c[3], 255));
            return;
        case Format::L8:
            p[0] = static_cast<uint8_t>(to_unorm_of(c[0], 255));
            return;
        case Format::A8:
            p[0] = static_cast<uint8_t>(to_unorm_of(c[3], 255));
            return;
        case Format::RGBA16F:
            for (int i = 0; i < 4; ++i) st16(p + 2 * i, float_to_half(c[size_t(i)]));
            return;
        case Format::RGBA32F:
            std::memcpy(p, c.data(), 16);
            return;
        case Format::R11G11B10F:
            st32(p, to_uf(c[0], 6) | to_uf(c[1], 6) << 11 | to_uf(c[2], 5) << 22);
            return;
        default:
            return;
    }
}

float read_depth(Format f, const uint8_t* p) {
    switch (f) {
        case Format::D16:
            return depth16(p);
        case Format::D24X8:
        case Format::D24S8:
            return depth24(p);
        case Format::D32F: {
            float d;
            std::memcpy(&d, p, 4);
            return d;
        }
        default:
            return 0.0f;
    }
}

float quantize_depth(Format f, float z) {
    switch (f) {
        case Format::D16:
            return unorm_of(to_unorm_of(z, 0xffff), 0xffff);
        case Format::D24X8:
        case Format::D24S8:
            return unorm_of(to_unorm_of(z, 0xffffff), 0xffffff);
        case Format::D32F:
            return std::clamp(z, 0.0f, 1.0f);
        default:
            return z;
    }
}

void write_depth(Format f, float z, uint8_t* p) {
    switch (f) {
        case Format::D16:
            st16(p, static_cast<uint16_t>(to_unorm_of(z, 0xffff)));
            return;
        case Format::D24X8:
            st32(p, to_unorm_of(z, 0xffffff));
            return;
        case Format::D24S8:
            st32(p, (ld32(p) & 0xff000000u) | to_unorm_of(z, 0xffffff));
            return;
        case Format::D32F: {
            float d = std::clamp(z, 0.0f, 1.0f);
            std::memcpy(p, &d, 4);
            return;
        }
        default:
            return;
    }
}

uint8_t read_stencil(Format f, const uint8_t* p) {
    if (f == Format::D24S8) return p[3];
    if (f == Format::S8) return p[0];
    return 0;
}

void write_stencil(Format f, uint8_t s, uint8_t* p) {
    if (f == Format::D24S8)
        p[3] = s;
    else if (f == Format::S8)
        p[0] = s;
}

float depth_resolution(Format f) {
    switch (f) {
        case Format::D16:
            return 1.0f / 65535.0f;
        case Format::D24X8:
        case Format::D24S8:
            return 1.0f / 16777215.0f;
        case Format::D32F:
            return 1.0f / 8388608.0f;  // 2^-23, the resolution near 1.0
        default:
            return 0.0f;
    }
}

uint32_t stencil_bits(Format f) {
    return f == Format::D24S8 || f == Format::S8 ? 8 : 0;
}

}  // namespace gpusim::func
