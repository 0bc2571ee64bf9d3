// The driver's general texture unpack (driver/texel_convert): client pixels
// of any format and type into an internal format's storage, as GL 4.6
// §8.4.4 (unpacking, conversion to floating point, conversion to RGBA) and
// §8.5 (Table 8.11's base components, clamping) define, rounded to the
// precision the storage keeps.

#include <GLES3/gl32.h>
#include <gtest/gtest.h>

#include <cstring>

#include "common/half.hpp"
#include "driver/texel_convert.hpp"
#include "func/texel.hpp"

namespace gpusim::driver {
namespace {

using gcs::Format;

constexpr uint32_t kRed = 0x1903, kRg = 0x8227, kRgb = 0x1907, kRgba = 0x1908, kBgra = 0x80E1,
                   kAlpha = 0x1906, kLuminance = 0x1909, kAbgr = 0x8000;
constexpr uint32_t kByte = 0x1400, kUByte = 0x1401, kShort = 0x1402, kFloat = 0x1406;
constexpr uint32_t kUShort4444 = 0x8033, kUShort4444Rev = 0x8365, kUByte332 = 0x8032,
                   kUInt8888Rev = 0x8367, kUInt1010102 = 0x8036;

// One texel through the unpack into `internal`, decoded as the texture unit
// sees it (before the base swizzle).
func::RGBA texel(uint32_t internal, uint32_t format, uint32_t type, std::vector<uint8_t> data) {
    const auto st = internal_storage(internal);
    EXPECT_TRUE(st.has_value()) << std::hex << internal;
    const std::vector<uint8_t> out = unpack_image(format, type, *st, 1, 1, 1, data);
    return func::decode(st->format, out.data());
}

template <typename T>
std::vector<uint8_t> bytes(std::initializer_list<T> v) {
    std::vector<uint8_t> b(v.size() * sizeof(T));
    std::memcpy(b.data(), v.begin(), b.size());
    return b;
}

TEST(TexelUnpack, SignedBytesConvertAsEquation2_2AndClampAtMinusOne) {
    // GL 4.6 §8.4.4.2, eq. 2.2: f = max(c / (2^(b-1) - 1), -1): -128 and
    // -127 are both -1.
    for (const int8_t c : {int8_t(-128), int8_t(-127)})
        EXPECT_EQ(texel(GL_R8_SNORM, kRed, kByte, bytes<int8_t>({c}))[0], -1.0f);
    EXPECT_EQ(texel(GL_R8_SNORM, kRed, kByte, bytes<int8_t>({127}))[0], 1.0f);
    EXPECT_NEAR(texel(GL_R8_SNORM, kRed, kByte, bytes<int8_t>({64}))[0], 64.0f / 127.0f, 1e-3f);
    // An unsigned normalized format clamps them to 0 (§8.5).
    EXPECT_EQ(texel(GL_R8, kRed, kByte, bytes<int8_t>({-100}))[0], 0.0f);
    EXPECT_EQ(texel(GL_R8, kRed, kShort, bytes<int16_t>({32767}))[0], 1.0f);
}

TEST(TexelUnpack, PackedTypesPutTheFirstElementHighUnlessReversed) {
    // GL 4.6 Table 8.6: GL_UNSIGNED_SHORT_4_4_4_4 holds the first element
    // (red) in bits 12-15; the _REV type in bits 0-3.
    const auto v = bytes<uint16_t>({0xF840});  // fields 15, 8, 4, 0 from the top
    const func::RGBA a = texel(GL_RGBA8, kRgba, kUShort4444, v);
    EXPECT_NEAR(a[0], 1.0f, 1e-6f);
    EXPECT_NEAR(a[1], 8.0f / 15.0f, 0.5f / 255);
    EXPECT_NEAR(a[2], 4.0f / 15.0f, 0.5f / 255);
    EXPECT_NEAR(a[3], 0.0f, 1e-6f);
    const func::RGBA r = texel(GL_RGBA8, kRgba, kUShort4444Rev, v);
    EXPECT_NEAR(r[0], 0.0f, 1e-6f);
    EXPECT_NEAR(r[3], 1.0f, 1e-6f);
    // With GL_BGRA the first element is blue.
    const func::RGBA b = texel(GL_RGBA8, kBgra, kUShort4444, v);
    EXPECT_NEAR(b[2], 1.0f, 1e-6f);
    EXPECT_NEAR(b[0], 4.0f / 15.0f, 0.5f / 255);
    // GL_UNSIGNED_INT_8_8_8_8_REV is the bytes in order on a little-endian host.
    const func::RGBA w = texel(GL_RGBA8, kRgba, kUInt8888Rev, bytes<uint8_t>({10, 20, 30, 40}));
    EXPECT_EQ(w, texel(GL_RGBA8, kRgba, kUByte, bytes<uint8_t>({10, 20, 30, 40})));
    // GL_ABGR_EXT: alpha first.
    const func::RGBA x = texel(GL_RGBA8, kAbgr, kUByte, bytes<uint8_t>({255, 0, 0, 51}));
    EXPECT_EQ(x, (func::RGBA{51.0f / 255, 0, 0, 1}));
}

TEST(TexelUnpack, TheBaseFormatTakesItsComponentsAsTable8_11Says) {
    const auto rgba = bytes<uint8_t>({51, 102, 153, 204});
    // GL_ALPHA takes A; GL_LUMINANCE takes R (as L); GL_INTENSITY takes R (as I).
    EXPECT_EQ(texel(0x803C /* GL_ALPHA8 */, kRgba, kUByte, rgba),
              (func::RGBA{0, 0, 0, 204.0f / 255}));
    EXPECT_EQ(texel(0x8040 /* GL_LUMINANCE8 */, kRgba, kUByte, rgba),
              (func::RGBA{51.0f / 255, 51.0f / 255, 51.0f / 255, 1}));
    EXPECT_EQ(texel(0x804B /* GL_INTENSITY8 */, kRgba, kUByte, rgba),
              (func::RGBA{51.0f / 255, 51.0f / 255, 51.0f / 255, 51.0f / 255}));
    // RGB drops alpha; client luminance becomes R, G and B (§8.4.4.3), and a
    // missing alpha is 1.
    EXPECT_EQ(texel(GL_RGB8, kRgba, kUByte, rgba)[3], 1.0f);
    EXPECT_EQ(texel(GL_RGBA8, kLuminance, kUByte, bytes<uint8_t>({102})),
              (func::RGBA{102.0f / 255, 102.0f / 255, 102.0f / 255, 1}));
    // Client alpha alone into GL_RED: R is 0.
    EXPECT_EQ(texel(GL_R8, kAlpha, kUByte, bytes<uint8_t>({255}))[0], 0.0f);
}

TEST(TexelUnpack, ValuesAreRoundedToThePrecisionTheGpuWouldStore) {
    // GL_R3_G3_B2 keeps 3, 3 and 2 bits: 0.5 rounds to 4/7, 3/7 ... per field.
    const func::RGBA c = texel(0x2A10, kRgb, kFloat, bytes<float>({0.5f, 0.2f, 0.5f}));
    EXPECT_NEAR(c[0], 4.0f / 7, 0.5f / 255);
    EXPECT_NEAR(c[1], 1.0f / 7, 0.5f / 255);
    EXPECT_NEAR(c[2], 2.0f / 3, 0.5f / 255);
    // GL_RGB10_A2's alpha has 2 bits: 0.4 is 1/3.
    EXPECT_NEAR(texel(GL_RGB10_A2, kRgba, kFloat, bytes<float>({0, 0, 0, 0.4f}))[3], 1.0f / 3,
                0.5f / 255);
    // GL_UNSIGNED_INT_10_10_10_2 data: the alpha field is the low 2 bits.
    EXPECT_NEAR(texel(GL_RGB10_A2, kRgba, kUInt1010102, bytes<uint32_t>({0x2u}))[3], 2.0f / 3,
                0.5f / 255);
    // GL_RGB4 in 4 bits, alpha 1.
    const func::RGBA f = texel(0x804F, kRgb, kUByte, bytes<uint8_t>({128, 0, 255}));
    EXPECT_NEAR(f[0], 8.0f / 15, 0.5f / 255);
    EXPECT_EQ(f[3], 1.0f);
    // GL_UNSIGNED_BYTE_3_3_2 data: red in the top 3 bits.
    EXPECT_NEAR(texel(GL_RGBA8, kRgb, kUByte332, bytes<uint8_t>({0xE0}))[0], 1.0f, 1e-6f);
    // Half floats hold a float format's values; 16-bit normalized ones to a 2048th.
    EXPECT_EQ(texel(GL_R16F, kRed, kFloat, bytes<float>({1.0f / 3}))[0],
              half_to_float(float_to_half(1.0f / 3)));
    EXPECT_NEAR(texel(0x822A /* GL_R16 */, kRed, 0x1403, bytes<uint16_t>({12345}))[0],
                12345.0f / 65535, 1.0f / 2048);
}

// Where GL leaves the rounding to the implementation, the driver rounds as
// llvmpipe's Mesa does (its format_utils.h), so that frames match the
// reference: piglit's teximage-colors tells the two apart.
TEST(TexelUnpack, RoundingFollowsTheReferencesConversions) {
    // A packed format of at most 8 bits a field: integer data through 8-bit
    // values. GL_SHORT 25754 (0.78597) is 200 in 8 bits, then 5 in 3 bits
    // ((200 * 7 + 127) / 255), where rounding 0.78597 * 7 = 5.502 would give 6.
    EXPECT_NEAR(texel(0x2A10 /* GL_R3_G3_B2 */, kRed, kShort, bytes<int16_t>({25754}))[0], 5.0f / 7,
                0.5f / 255);
    // GL_BYTE 88 is 177 in 8 bits (88 * 2 + 88 / 64, the bits repeated), then 22 in 5.
    EXPECT_NEAR(texel(0x8050 /* GL_RGB5 */, kRed, kByte, bytes<int8_t>({88}))[0], 22.0f / 31,
                0.5f / 255);
    // Floats too, unless they are RGBA floats, which are packed as they are.
    const float f = 0.17789441f;  // 45 in 8 bits: 5 in 5 bits; 5.51 rounds to 6
    EXPECT_NEAR(texel(0x8050, kRed, kFloat, bytes<float>({f}))[0], 5.0f / 31, 0.5f / 255);
    EXPECT_NEAR(texel(0x8050, kRgba, kFloat, bytes<float>({f, 0, 0, 1}))[0], 6.0f / 31, 0.5f / 255);
    // A signed format from a wider signed one: an arithmetic shift, -23300 >> 8 = -92.
    EXPECT_NEAR(texel(GL_R8_SNORM, kRed, kShort, bytes<int16_t>({-23300}))[0], -92.0f / 127, 1e-3f);
    // EXT_packed_float: the 11-bit float's mantissa is the float's, truncated.
    const func::RGBA t = texel(GL_R11F_G11F_B10F, kRgb, kFloat, bytes<float>({0.99f, 0, 0}));
    EXPECT_EQ(t[0], 1.0f - 1.0f / 64) << "0.99 = (1 + 62.72 / 64) / 2: mantissa 62, not 63";
}

TEST(TexelUnpack, SharedExponentRoundsToNineBitMantissas) {
    // EXT_texture_shared_exponent: the largest component sets the exponent;
    // 1.0 and 0.5 are exact, and a component below the largest's 512th is 0.
    const func::RGBA c = texel(GL_RGB9_E5, kRgb, kFloat, bytes<float>({1.0f, 0.5f, 0.001f}));
    EXPECT_EQ(c[0], 1.0f);
    EXPECT_EQ(c[1], 0.5f);
    EXPECT_EQ(c[2], 0.0f);
}

TEST(TexelUnpack, ABaseFormatInAWiderGpuFormatReadsItsMissingComponentsAsZeroAndOne) {
    EXPECT_EQ(base_swizzle(*internal_storage(GL_R16F)), (std::array<uint8_t, 4>{0, 4, 4, 5}));
    EXPECT_EQ(base_swizzle(*internal_storage(GL_RG32F)), (std::array<uint8_t, 4>{0, 1, 4, 5}));
    EXPECT_EQ(base_swizzle(*internal_storage(0x804F /* GL_RGB4 */)),
              (std::array<uint8_t, 4>{0, 1, 2, 5}));
    EXPECT_EQ(base_swizzle(*internal_storage(0x8C47 /* GL_SLUMINANCE8 */)),
              (std::array<uint8_t, 4>{0, 0, 0, 5}));
    // A GPU format that is the base format already needs none.
    EXPECT_EQ(base_swizzle(*internal_storage(GL_R8)), (std::array<uint8_t, 4>{0, 1, 2, 3}));
    EXPECT_EQ(base_swizzle(*internal_storage(0x8040 /* GL_LUMINANCE8 */)),
              (std::array<uint8_t, 4>{0, 1, 2, 3}));
}

TEST(TexelUnpack, ClientFormatsAndTypesThatDoNotMatchAreNotKnown) {
    EXPECT_TRUE(client_format_known(kRg, kShort));
    EXPECT_TRUE(client_format_known(kBgra, kUInt8888Rev));
    EXPECT_FALSE(client_format_known(kRg, kUShort4444)) << "a 4-field type for 2 elements";
    EXPECT_FALSE(client_format_known(kRgba, kUByte332));
    EXPECT_FALSE(client_format_known(0x8D94 /* GL_RED_INTEGER */, kUByte));
    // GL 4.6 Table 8.8: a three-field packed type is RGB data, a four-field one RGBA or BGRA.
    EXPECT_TRUE(client_format_known(kRgb, kUByte332));
    EXPECT_FALSE(client_format_known(0x80E0 /* GL_BGR */, kUByte332));
    EXPECT_FALSE(client_format_known(0x80E0 /* GL_BGR */, 0x8C3B /* 10F_11F_11F_REV */));
}

// GL 4.6 §8.4.4.1: "the number of components or indices in a row is l (the
// row length or the width) ... k = a/s ceil(snl/a)" elements from one row
// to the next; the first SKIP_PIXELS groups and SKIP_ROWS rows are skipped,
// and with UNPACK_SWAP_BYTES each element's bytes are reversed.
TEST(TexelUnpack, TheUnpackStateSelectsRowsPixelsAndSwapsElements) {
    PixelUnpack u;
    u.alignment = 4;
    u.row_length = 3;
    u.skip_rows = 1;
    u.skip_pixels = 1;
    // 3 pixels of 2 bytes: rows of 6 bytes padded to 8.
    std::vector<uint8_t> src(8 * 3);
    for (size_t i = 0; i < src.size(); ++i) src[i] = uint8_t(i);
    uint64_t need = 0;
    auto out = select_client_image(2, 2, 2, 2, 1, u, src, need);
    ASSERT_TRUE(out);
    EXPECT_EQ(need, 8u * 2 + 2 + 4);  // row 2's pixels 1 and 2 end at byte 22
    EXPECT_EQ(*out, (std::vector<uint8_t>{10, 11, 12, 13, 18, 19, 20, 21}));
    u.swap_bytes = true;
    out = select_client_image(2, 2, 2, 2, 1, u, src, need);
    EXPECT_EQ(*out, (std::vector<uint8_t>{11, 10, 13, 12, 19, 18, 21, 20}));
    // Too short a source is refused, saying what it needs.
    EXPECT_FALSE(select_client_image(2, 2, 2, 2, 1, u, std::span(src).first(21), need));
    EXPECT_EQ(need, 22u);
    EXPECT_EQ(client_swap_bytes(kRgba, kUByte), 1u);
    EXPECT_EQ(client_swap_bytes(kRgba, kShort), 2u);
    EXPECT_EQ(client_swap_bytes(kBgra, kUInt8888Rev), 4u);
}

}  // namespace
}  // namespace gpusim::driver
