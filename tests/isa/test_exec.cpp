// Execution of compiled shaders on the warp interpreter, checked against
// values computed independently on the CPU with GLM and the C++ library.
// Each GLSL built-in the committed traces use, each instruction class, the
// edge cases the specifications define, divergence, and derivatives.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <functional>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>
#include <random>

#include "support/shader_runner.hpp"

using namespace gpusim;
using test::FragmentRun;

namespace {

const char* kVaryings = "varying highp vec4 v; varying highp vec4 w;";

// A lane's inputs: v and w, two vec4 varyings.
struct LaneIn {
    glm::vec4 v, w;
};

std::vector<LaneIn> lanes16(uint32_t seed, float lo = -4.0f, float hi = 4.0f) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> d(lo, hi);
    std::vector<LaneIn> out(16);
    for (auto& l : out) {
        l.v = {d(rng), d(rng), d(rng), d(rng)};
        l.w = {d(rng), d(rng), d(rng), d(rng)};
    }
    return out;
}

// Runs `expr` (a vec4 expression of v and w) and compares every lane with `ref`.
void check_expr(const std::string& expr, const std::function<glm::vec4(glm::vec4, glm::vec4)>& ref,
                const std::vector<LaneIn>& in, float rel_tol = 1e-5f, float abs_tol = 1e-6f,
                int version = 100) {
    std::string fs;
    if (version == 100) {
        fs = "precision highp float;\nvarying highp vec4 v;\nvarying highp vec4 w;\nvoid main() { "
             "gl_FragColor = vec4(" +
             expr + "); }\n";
    } else {
        fs = "#version " + std::to_string(version) +
             " es\nprecision highp float;\nin highp vec4 v;\nin highp vec4 w;\nout "
             "vec4 o;\nvoid main() { o = vec4(" +
             expr + "); }\n";
    }
    const std::string vary = version == 100 ? kVaryings : "out highp vec4 v; out highp vec4 w;";
    FragmentRun r(fs, vary);
    for (uint32_t l = 0; l < in.size(); ++l) {
        r.input("v", l, {in[l].v.x, in[l].v.y, in[l].v.z, in[l].v.w});
        r.input("w", l, {in[l].w.x, in[l].w.y, in[l].w.z, in[l].w.w});
    }
    r.run();
    for (uint32_t l = 0; l < in.size(); ++l) {
        const glm::vec4 want = ref(in[l].v, in[l].w);
        const auto got = r.color(l);
        for (int c = 0; c < 4; ++c) {
            const float g = got[size_t(c)], e = want[c];
            if (std::isnan(e)) {
                EXPECT_TRUE(std::isnan(g))
                    << expr << " lane " << l << "." << c << ": expected NaN, got " << g;
                continue;
            }
            if (std::isinf(e)) {
                EXPECT_EQ(g, e) << expr << " lane " << l << "." << c;
                continue;
            }
            EXPECT_NEAR(g, e, abs_tol + rel_tol * std::fabs(e))
                << expr << " lane " << l << "." << c << " v=(" << in[l].v.x << "," << in[l].v.y
                << "," << in[l].v.z << "," << in[l].v.w << ")";
        }
    }
}

glm::vec4 s4(float x) {
    return glm::vec4(x);
}

}  // namespace

// ---- ALU and SFU: the built-ins of GLSL ES 1.00 §8 ----------------------------

TEST(Builtins, AngleAndTrigonometry) {
    auto in = lanes16(1);
    check_expr(
        "radians(v)", [](auto v, auto) { return glm::radians(v); }, in);
    check_expr(
        "degrees(v)", [](auto v, auto) { return glm::degrees(v); }, in);
    check_expr(
        "sin(v)", [](auto v, auto) { return glm::sin(v); }, in);
    check_expr(
        "cos(v)", [](auto v, auto) { return glm::cos(v); }, in);
    check_expr(
        "tan(v * 0.3)", [](auto v, auto) { return glm::tan(v * 0.3f); }, in, 1e-4f);
    auto unit = lanes16(2, -1.0f, 1.0f);
    // asin/acos/atan are polynomial sequences on the ALU, accurate to ~1e-5.
    check_expr(
        "asin(v)", [](auto v, auto) { return glm::asin(v); }, unit, 0, 3e-5f);
    check_expr(
        "acos(v)", [](auto v, auto) { return glm::acos(v); }, unit, 0, 3e-5f);
    check_expr(
        "atan(v * 10.0)", [](auto v, auto) { return glm::atan(v * 10.0f); }, unit, 0, 3e-5f);
    check_expr(
        "atan(v, w)", [](auto v, auto w) { return glm::atan(v, w); }, in, 0, 3e-5f);
}

TEST(Builtins, Exponential) {
    auto pos = lanes16(3, 0.01f, 8.0f);
    check_expr(
        "pow(v, w * 0.5)", [](auto v, auto w) { return glm::pow(v, w * 0.5f); }, pos, 1e-5f);
    check_expr(
        "exp(v)", [](auto v, auto) { return glm::exp(v); }, pos, 1e-5f);
    check_expr(
        "log(v)", [](auto v, auto) { return glm::log(v); }, pos, 1e-5f, 1e-6f);
    check_expr(
        "exp2(v)", [](auto v, auto) { return glm::exp2(v); }, pos);
    check_expr(
        "log2(v)", [](auto v, auto) { return glm::log2(v); }, pos, 1e-6f, 1e-6f);
    check_expr(
        "sqrt(v)", [](auto v, auto) { return glm::sqrt(v); }, pos);
    check_expr(
        "inversesqrt(v)", [](auto v, auto) { return glm::inversesqrt(v); }, pos, 1e-6f);
}

TEST(Builtins, Common) {
    auto in = lanes16(4);
    check_expr(
        "abs(v)", [](auto v, auto) { return glm::abs(v); }, in, 0, 0);
    check_expr(
        "sign(v)", [](auto v, auto) { return glm::sign(v); }, in, 0, 0);
    check_expr(
        "floor(v)", [](auto v, auto) { return glm::floor(v); }, in, 0, 0);
    check_expr(
        "ceil(v)", [](auto v, auto) { return glm::ceil(v); }, in, 0, 0);
    check_expr(
        "fract(v)", [](auto v, auto) { return glm::fract(v); }, in, 0, 1e-6f);
    check_expr(
        "mod(v, w)", [](auto v, auto w) { return v - w * glm::floor(v / w); }, in, 1e-5f, 1e-5f);
    check_expr(
        "mod(v, 1.5)", [](auto v, auto) { return glm::mod(v, 1.5f); }, in, 1e-5f, 1e-5f);
    check_expr(
        "min(v, w)", [](auto v, auto w) { return glm::min(v, w); }, in, 0, 0);
    check_expr(
        "max(v, 0.5)", [](auto v, auto) { return glm::max(v, 0.5f); }, in, 0, 0);
    check_expr(
        "clamp(v, -1.0, w.x)", [](auto v, auto w) { return glm::min(glm::max(v, -1.0f), w.x); }, in,
        0, 0);
    check_expr(
        "mix(v, w, 0.25)", [](auto v, auto w) { return glm::mix(v, w, 0.25f); }, in, 1e-6f, 1e-6f);
    check_expr(
        "mix(v, w, v.zwxy)",
        [](auto v, auto w) { return v + (w - v) * glm::vec4(v.z, v.w, v.x, v.y); }, in, 1e-6f,
        1e-5f);
    check_expr(
        "step(0.0, v)", [](auto v, auto) { return glm::step(0.0f, v); }, in, 0, 0);
    check_expr(
        "step(w, v)", [](auto v, auto w) { return glm::step(w, v); }, in, 0, 0);
    check_expr(
        "smoothstep(-2.0, 3.0, v)", [](auto v, auto) { return glm::smoothstep(-2.0f, 3.0f, v); },
        in, 1e-5f, 1e-6f);
}

TEST(Builtins, Geometric) {
    auto in = lanes16(5);
    check_expr(
        "length(v)", [](auto v, auto) { return s4(glm::length(v)); }, in, 1e-6f);
    check_expr(
        "distance(v, w)", [](auto v, auto w) { return s4(glm::distance(v, w)); }, in, 1e-6f);
    check_expr(
        "dot(v, w)", [](auto v, auto w) { return s4(glm::dot(v, w)); }, in, 1e-6f, 1e-5f);
    check_expr(
        "cross(v.xyz, w.xyz), 1.0",
        [](auto v, auto w) { return glm::vec4(glm::cross(glm::vec3(v), glm::vec3(w)), 1); }, in,
        1e-6f, 1e-5f);
    check_expr(
        "normalize(v)", [](auto v, auto) { return glm::normalize(v); }, in, 1e-6f, 1e-6f);
    check_expr(
        "faceforward(v, w, v.wzyx)",
        [](auto v, auto w) { return glm::faceforward(v, w, glm::vec4(v.w, v.z, v.y, v.x)); }, in, 0,
        0);
    check_expr(
        "reflect(v, normalize(w))",
        [](auto v, auto w) { return glm::reflect(v, glm::normalize(w)); }, in, 1e-5f, 1e-5f);
    check_expr(
        "refract(normalize(v), normalize(w), 0.66)",
        [](auto v, auto w) { return glm::refract(glm::normalize(v), glm::normalize(w), 0.66f); },
        in, 1e-5f, 1e-5f);
}

TEST(Builtins, MatricesAndVectorRelations) {
    auto in = lanes16(6);
    check_expr(
        "mat4(v, w, v.yzwx, w.wzyx) * vec4(1.0, -2.0, 0.5, 3.0)",
        [](auto v, auto w) {
            glm::mat4 m(v, w, glm::vec4(v.y, v.z, v.w, v.x), glm::vec4(w.w, w.z, w.y, w.x));
            return m * glm::vec4(1, -2, 0.5f, 3);
        },
        in, 1e-6f, 1e-5f);
    check_expr(
        "vec4(1.0, -2.0, 0.5, 3.0) * mat4(v, w, v.yzwx, w.wzyx)",
        [](auto v, auto w) {
            glm::mat4 m(v, w, glm::vec4(v.y, v.z, v.w, v.x), glm::vec4(w.w, w.z, w.y, w.x));
            return glm::vec4(1, -2, 0.5f, 3) * m;
        },
        in, 1e-6f, 1e-5f);
    check_expr(
        "(mat2(v) * mat2(w))[1], matrixCompMult(mat2(v), mat2(w))[0]",
        [](auto v, auto w) {
            glm::mat2 a(v.x, v.y, v.z, v.w), b(w.x, w.y, w.z, w.w);
            glm::mat2 p = a * b, c = glm::matrixCompMult(a, b);
            return glm::vec4(p[1], c[0]);
        },
        in, 1e-6f, 1e-5f);
    check_expr(
        "vec4(lessThan(v, w)) + 2.0 * vec4(greaterThanEqual(v, w)) + vec4(any(lessThan(v, w)), "
        "all(lessThan(v, w)), 0, 0)",
        [](auto v, auto w) {
            glm::vec4 lt(glm::lessThan(v, w)), ge(glm::greaterThanEqual(v, w));
            return lt + 2.0f * ge +
                   glm::vec4(glm::any(glm::lessThan(v, w)), glm::all(glm::lessThan(v, w)), 0, 0);
        },
        in, 0, 0);
}

TEST(Builtins, GlslEs3Additions) {
    auto in = lanes16(7);
    check_expr(
        "round(v * 2.0) + trunc(w)",
        [](auto v, auto w) { return glm::roundEven(v * 2.0f) + glm::trunc(w); }, in, 0, 0, 300);
    check_expr(
        "sinh(v * 0.5) + cosh(w * 0.5)",
        [](auto v, auto w) { return glm::sinh(v * 0.5f) + glm::cosh(w * 0.5f); }, in, 1e-5f, 1e-5f,
        300);
    check_expr(
        "tanh(v)", [](auto v, auto) { return glm::tanh(v); }, in, 1e-5f, 1e-6f, 300);
    check_expr(
        "vec4(determinant(mat3(v.xyz, w.xyz, v.wzy)))",
        [](auto v, auto w) {
            return s4(
                glm::determinant(glm::mat3(glm::vec3(v), glm::vec3(w), glm::vec3(v.w, v.z, v.y))));
        },
        in, 1e-5f, 1e-4f, 300);
    check_expr(
        "inverse(mat2(v))[1], transpose(mat2(w))[0]",
        [](auto v, auto w) {
            glm::mat2 a(v.x, v.y, v.z, v.w), b(w.x, w.y, w.z, w.w);
            return glm::vec4(glm::inverse(a)[1], glm::transpose(b)[0]);
        },
        in, 1e-4f, 1e-4f, 300);
    check_expr(
        "inverse(mat4(v, w, v.yzwx + vec4(2,0,0,0), w.wzyx + vec4(0,0,3,0)))[2]",
        [](auto v, auto w) {
            glm::mat4 m(v, w, glm::vec4(v.y + 2, v.z, v.w, v.x), glm::vec4(w.w, w.z, w.y + 3, w.x));
            return glm::inverse(m)[2];
        },
        in, 2e-3f, 2e-3f, 300);
}

namespace {

// Runs `code`, GLSL ES 3.10 fragment statements that set `uvec2 r` from
// the lane's integers a and b (flat uvec4 inputs), and compares r with
// `ref` bit for bit (each 32-bit result leaves as two 16-bit halves).
void check_bits(const std::string& code,
                const std::function<std::array<uint32_t, 2>(glm::uvec4, glm::uvec4)>& ref,
                const std::vector<std::pair<glm::uvec4, glm::uvec4>>& in) {
    const std::string fs =
        "#version 310 es\nprecision highp float;\nprecision highp int;\nflat in highp uvec4 "
        "a;\nflat in highp uvec4 b;\nout vec4 o;\nvoid main() { uvec2 r;\n" +
        code +
        "\n  o = vec4(float(r.x & 0xffffu), float(r.x >> 16u), float(r.y & 0xffffu), "
        "float(r.y >> 16u)); }\n";
    FragmentRun run(fs, "flat out highp uvec4 a; flat out highp uvec4 b;");
    auto bits = [](glm::uvec4 u) {
        return std::vector<float>{std::bit_cast<float>(u.x), std::bit_cast<float>(u.y),
                                  std::bit_cast<float>(u.z), std::bit_cast<float>(u.w)};
    };
    for (uint32_t l = 0; l < in.size(); ++l) {
        run.input("a", l, bits(in[l].first));
        run.input("b", l, bits(in[l].second));
    }
    run.run();
    for (uint32_t l = 0; l < in.size(); ++l) {
        const auto want = ref(in[l].first, in[l].second);
        const auto got = run.color(l);
        for (size_t i = 0; i < 2; ++i) {
            const uint32_t g = uint32_t(got[2 * i]) | (uint32_t(got[2 * i + 1]) << 16);
            EXPECT_EQ(g, want[i]) << code << "\nlane " << l << " component " << i << std::hex
                                  << " a=(" << in[l].first.x << "," << in[l].first.y << ","
                                  << in[l].first.z << "," << in[l].first.w << ") b=("
                                  << in[l].second.x << "," << in[l].second.y << ")";
        }
    }
}

std::vector<std::pair<glm::uvec4, glm::uvec4>> words16(uint32_t seed) {
    std::mt19937 rng(seed);
    std::vector<std::pair<glm::uvec4, glm::uvec4>> out(16);
    for (auto& [a, b] : out) {
        a = {rng(), rng(), rng(), rng()};
        b = {rng(), rng(), rng(), rng()};
    }
    // The edges: zero, all ones, the sign bit alone, one.
    out[0].first = {0u, ~0u, 0x80000000u, 1u};
    out[1].first = {~0u, 0u, 1u, 0x80000000u};
    out[2].second = {0u, 32u, 0u, 0u};  // offset 0, 32 bits
    return out;
}

// Reference bit operations, one bit at a time, from GLSL ES 3.10 §8.8's words.
uint32_t bit(uint32_t v, uint32_t i) {
    return (v >> i) & 1u;
}
uint32_t ref_find_lsb(uint32_t v) {
    for (uint32_t i = 0; i < 32; ++i)
        if (bit(v, i)) return i;
    return ~0u;
}
uint32_t ref_find_msb(uint32_t v, bool sign) {
    // "For positive integers, the result will be the bit number of the most
    // significant 1-bit. For negative integers, the result will be the bit
    // number of the most significant 0-bit. For a value of zero or negative
    // one, -1 will be returned."
    const uint32_t other = sign ? bit(v, 31) : 0u;
    for (int i = 31; i >= 0; --i)
        if (bit(v, uint32_t(i)) != other) return uint32_t(i);
    return ~0u;
}
uint32_t ref_extract(uint32_t v, uint32_t off, uint32_t bits, bool sign) {
    uint32_t r = 0;
    for (uint32_t i = 0; i < bits; ++i) r |= bit(v, off + i) << i;
    if (sign && bits && bit(r, bits - 1))
        for (uint32_t i = bits; i < 32; ++i) r |= 1u << i;
    return r;
}
// In-range offsets and widths from b: "the result will be undefined if
// offset or bits is negative, or if the sum of offset and bits is greater
// than 32".
uint32_t field_offset(glm::uvec4 b) {
    return b.x % 33u;
}
uint32_t field_bits(glm::uvec4 b) {
    return (b.y % 33u) * (32u - field_offset(b)) / 32u;
}
const char* kField =
    "int off = int(b.x % 33u); int bits = int((b.y % 33u) * (32u - b.x % 33u) / 32u);";

}  // namespace

// GLSL ES 3.10 §8.8, integer functions, against the words of the spec.
TEST(Builtins, IntegerFunctionsAsGlslEs310Defines) {
    const auto in = words16(3);
    check_bits(
        "r = uvec2(bitCount(a.x), bitCount(int(a.y)));",
        [](auto a, auto) {
            uint32_t x = 0, y = 0;
            for (uint32_t i = 0; i < 32; ++i) x += bit(a.x, i), y += bit(a.y, i);
            return std::array<uint32_t, 2>{x, y};
        },
        in);
    check_bits(
        "r = uvec2(findLSB(a.x), findMSB(a.y));",
        [](auto a, auto) {
            return std::array<uint32_t, 2>{ref_find_lsb(a.x), ref_find_msb(a.y, false)};
        },
        in);
    check_bits(
        "r = uvec2(findMSB(int(a.z)), findMSB(int(a.w)));",
        [](auto a, auto) {
            return std::array<uint32_t, 2>{ref_find_msb(a.z, true), ref_find_msb(a.w, true)};
        },
        in);
    check_bits(
        "r = uvec2(bitfieldReverse(a.x), bitfieldReverse(int(a.y)));",
        [](auto a, auto) {
            uint32_t x = 0, y = 0;
            for (uint32_t i = 0; i < 32; ++i)
                x |= bit(a.x, i) << (31 - i), y |= bit(a.y, i) << (31 - i);
            return std::array<uint32_t, 2>{x, y};
        },
        in);
    check_bits(
        std::string(kField) +
            "r = uvec2(bitfieldExtract(a.x, off, bits), bitfieldExtract(int(a.y), off, bits));",
        [](auto a, auto b) {
            return std::array<uint32_t, 2>{ref_extract(a.x, field_offset(b), field_bits(b), false),
                                           ref_extract(a.y, field_offset(b), field_bits(b), true)};
        },
        in);
    check_bits(
        std::string(kField) +
            "r = uvec2(bitfieldInsert(a.x, a.y, off, bits), bitfieldInsert(a.z, a.w, 0, 32));",
        [](auto a, auto b) {
            uint32_t r = a.x;
            for (uint32_t i = 0; i < field_bits(b); ++i) {
                const uint32_t at = field_offset(b) + i;
                r = (r & ~(1u << at)) | (bit(a.y, i) << at);
            }
            return std::array<uint32_t, 2>{r, a.w};
        },
        in);
    // "carry is set to 0 if the sum was less than 2^32, or to 1 otherwise";
    // "borrow is set to 0 if x >= y, or to 1 otherwise".
    check_bits(
        "uint c, d; uint s = uaddCarry(a.x, b.x, c); uint t = usubBorrow(a.y, b.y, d);"
        "r = uvec2(s ^ t, c + 2u * d);",
        [](auto a, auto b) {
            const uint64_t sum = uint64_t(a.x) + b.x;
            return std::array<uint32_t, 2>{uint32_t(sum) ^ (a.y - b.y),
                                           uint32_t(sum >> 32) + 2u * (a.y < b.y)};
        },
        in);
    // umulExtended / imulExtended: "the 32 least-significant bits ... in lsb
    // and the 32 most-significant bits in msb" of the 64-bit product.
    check_bits(
        "uint hi, lo; umulExtended(a.x, b.x, hi, lo); r = uvec2(hi, lo);",
        [](auto a, auto b) {
            const uint64_t p = uint64_t(a.x) * b.x;
            return std::array<uint32_t, 2>{uint32_t(p >> 32), uint32_t(p)};
        },
        in);
    check_bits(
        "int hi, lo; imulExtended(int(a.y), int(b.y), hi, lo); r = uvec2(hi, lo);",
        [](auto a, auto b) {
            const int64_t p = int64_t(int32_t(a.y)) * int64_t(int32_t(b.y));
            return std::array<uint32_t, 2>{uint32_t(uint64_t(p) >> 32), uint32_t(p)};
        },
        in);
}

// GLSL ES 3.10 §8.4, floating-point pack and unpack: the spec's conversions,
// on values whose fields are worked out by hand.
TEST(Builtins, PackAndUnpackAsGlslEs310Defines) {
    const std::vector<std::pair<glm::uvec4, glm::uvec4>> in(16);
    // packUnorm4x8: round(clamp(c, 0, +1) * 255.0), the first component in
    // the least significant bits; 0.5 * 255 = 127.5 rounds to 128 (even).
    // packSnorm4x8: round(clamp(c, -1, +1) * 127.0), -1 is 0x81.
    check_bits(
        "r = uvec2(packUnorm4x8(vec4(0.0, 1.0, 0.5, -1.0)), "
        "packSnorm4x8(vec4(-1.0, 1.0, 0.5, -2.0)));",
        [](auto, auto) {
            return std::array<uint32_t, 2>{0x0080ff00u, 0x81407f81u};
        },
        in);
    // packUnorm2x16(0.25, 2.0): 16383.75 -> 16384, 2.0 clamps to 65535;
    // packSnorm2x16(-0.5, 0.25): -16383.5 -> -16384 (even), 8191.75 -> 8192.
    check_bits(
        "r = uvec2(packUnorm2x16(vec2(0.25, 2.0)), packSnorm2x16(vec2(-0.5, 0.25)));",
        [](auto, auto) {
            return std::array<uint32_t, 2>{0xffff4000u, 0x2000c000u};
        },
        in);
    // packHalf2x16: 1.0 is 0x3c00, -2.0 0xc000, 65520 overflows to infinity
    // (0x7c00), 2^-24 is the smallest subnormal (0x0001).
    check_bits(
        "r = uvec2(packHalf2x16(vec2(1.0, -2.0)), packHalf2x16(vec2(65520.0, "
        "exp2(-24.0))));",
        [](auto, auto) {
            return std::array<uint32_t, 2>{0xc0003c00u, 0x00017c00u};
        },
        in);
    // The unpacks: f / 255.0 and clamp(f / 127.0, -1, +1) (-128 gives -1;
    // a quotient as the product with the rounded reciprocal, as Mesa's NIR
    // lowers it), and the halves back.
    check_bits(
        "vec4 u = unpackUnorm4x8(0xff80ff00u); vec4 s = unpackSnorm4x8(0x7f80c000u);"
        "vec2 h = unpackHalf2x16(0xc0003c00u);"
        "bool exact = u.x == 0.0 && u.y == 1.0 && u.w == 1.0 && s.x == 0.0 && s.z == -1.0 "
        "&& s.w == 1.0 && h == vec2(1.0, -2.0);"
        "r = uvec2(floatBitsToUint(u.z), exact ? floatBitsToUint(s.y) : 0u);",
        [](auto, auto) {
            return std::array<uint32_t, 2>{std::bit_cast<uint32_t>(128.0f * (1.0f / 255.0f)),
                                           std::bit_cast<uint32_t>(-64.0f * (1.0f / 127.0f))};
        },
        in);
    check_bits(
        "vec2 u = unpackUnorm2x16(0x8000ffffu); vec2 s = unpackSnorm2x16(0x80007fffu);"
        "r = uvec2(floatBitsToUint(u.y), floatBitsToUint(s.y));",
        [](auto, auto) {
            return std::array<uint32_t, 2>{std::bit_cast<uint32_t>(32768.0f * (1.0f / 65535.0f)),
                                           std::bit_cast<uint32_t>(-1.0f)};
        },
        in);
}

// GLSL ES 3.10 §8.3: frexp splits x into a significand in [0.5, 1.0) and
// an exponent, x = significand * 2^exponent, and zero into zero and 0;
// ldexp builds x * 2^exp, also where 2^exp alone would not be a float.
TEST(Builtins, FrexpAndLdexpAsGlslEs310Defines) {
    const std::vector<std::pair<glm::uvec4, glm::uvec4>> in(16);
    check_bits(
        "int e; float m = frexp(-12.0, e); int z; float n = frexp(0.0, z);"
        "r = uvec2(floatBitsToUint(m), uint(e + 100 * z) + (n == 0.0 ? 1000u : 0u));",
        [](auto, auto) {
            return std::array<uint32_t, 2>{std::bit_cast<uint32_t>(-0.75f), 4u + 1000u};
        },
        in);
    check_bits(
        "r = uvec2(floatBitsToUint(ldexp(0.75, 4)), floatBitsToUint(ldexp(exp2(-100.0), 200)));",
        [](auto, auto) {
            return std::array<uint32_t, 2>{std::bit_cast<uint32_t>(12.0f),
                                           std::bit_cast<uint32_t>(0x1p100f)};
        },
        in);
}

// ---- edge cases the specifications define ------------------------------------

TEST(EdgeCases, DenormalsAreFlushedToZeroAsLlvmpipeRunsShaders) {
    // GLSL 4.60 §4.7.1 lets denormalized values be flushed to zero; llvmpipe
    // runs shaders so (FTZ and DAZ), and the interpreter does the same: a
    // product below the smallest normal is a zero of its sign, and a
    // denormal operand reads as zero. The inputs come from varyings, so that
    // the compiler cannot fold them.
    std::vector<std::pair<glm::uvec4, glm::uvec4>> in(
        16, {glm::uvec4(std::bit_cast<uint32_t>(-0x1p-70f), std::bit_cast<uint32_t>(0x1p-70f),
                        1u /* the smallest denormal */, std::bit_cast<uint32_t>(1.0f)),
             glm::uvec4(0)});
    check_bits(
        "r = uvec2(floatBitsToUint(uintBitsToFloat(a.x) * uintBitsToFloat(a.y)),"
        "          floatBitsToUint(uintBitsToFloat(a.z) * uintBitsToFloat(a.w)));",
        [](auto, auto) {
            return std::array<uint32_t, 2>{0x80000000u, 0u};
        },
        in);
    // A normal result is untouched: 2^-60 * 2^-60 = 2^-120.
    in.assign(16, {glm::uvec4(std::bit_cast<uint32_t>(0x1p-60f), std::bit_cast<uint32_t>(0x1p-60f),
                              0u, 0u),
                   glm::uvec4(0)});
    check_bits(
        "r = uvec2(floatBitsToUint(uintBitsToFloat(a.x) * uintBitsToFloat(a.y)), 0u);",
        [](auto, auto) {
            return std::array<uint32_t, 2>{std::bit_cast<uint32_t>(0x1p-120f), 0u};
        },
        in);
}

// GLSL 4.60 §4.7.1 lets a compiler fuse a product and a sum, but the
// reference (Mesa's llvmpipe) keeps them apart, and the rounding differs:
// FLT_MAX * FLT_MAX - inf is inf - inf, NaN, where fma(FLT_MAX, FLT_MAX,
// -inf) is -inf. The optimizer must not fuse what the source did not; an
// fma() stays fused (GLSL ES 3.20 §8.3).
TEST(EdgeCases, AProductAndASumAreNotFusedButFmaIs) {
    const float big = std::numeric_limits<float>::max(),
                inf = std::numeric_limits<float>::infinity();
    std::vector<LaneIn> in(16);
    for (auto& l : in) l = {{big, big, inf, 0}, {0, 0, 0, 0}};
    check_expr(
        "v.x * v.y - v.z, fma(v.x, v.y, -v.z), v.x * v.y + v.w, 1.0",
        [&](auto, auto) {
            return glm::vec4(std::numeric_limits<float>::quiet_NaN(), -inf, inf, 1.0f);
        },
        in, 0, 0, 320);
}

TEST(EdgeCases, NanAndInfinityThroughMinMaxClamp) {
    const float nan = std::numeric_limits<float>::quiet_NaN(),
                inf = std::numeric_limits<float>::infinity();
    std::vector<LaneIn> in(16);
    for (auto& l : in) l = {{nan, inf, -inf, 2.0f}, {1.0f, 1.0f, 1.0f, nan}};
    // GLSL ES leaves min/max of a NaN undefined; the ISA's FMIN/FMAX return the
    // other operand (IEEE 754 minNum/maxNum), as SPIR-V's NMin/NMax define.
    check_expr(
        "min(v, w)",
        [](auto, auto) {
            return glm::vec4(1.0f, 1.0f, -std::numeric_limits<float>::infinity(), 2.0f);
        },
        in, 0, 0);
    check_expr(
        "max(v, w)",
        [](auto, auto) {
            return glm::vec4(1.0f, std::numeric_limits<float>::infinity(), 1.0f, 2.0f);
        },
        in, 0, 0);
    // clamp is min(max(x, lo), hi): infinities clamp, a NaN becomes lo.
    check_expr(
        "clamp(v, -1.0, 1.0)", [](auto, auto) { return glm::vec4(-1.0f, 1.0f, -1.0f, 1.0f); }, in,
        0, 0);
    check_expr(
        "vec4(isnan(v.x), isinf(v.y), isinf(v.z), isnan(v.w))",
        [](auto, auto) { return glm::vec4(1, 1, 1, 0); }, in, 0, 0, 300);
}

TEST(EdgeCases, NormalizeZeroAndPowNegativeBase) {
    std::vector<LaneIn> in(16);
    for (auto& l : in) l = {{0, 0, 0, 0}, {-2.0f, 2.0f, 0.0f, 1.0f}};
    const float nan = std::numeric_limits<float>::quiet_NaN();
    // normalize(0) divides by a zero length: undefined in GLSL; here 0 * rsq(0) = 0 * inf = NaN.
    check_expr(
        "normalize(v)", [=](auto, auto) { return glm::vec4(nan); }, in);
    // pow(x, y) is exp2(y * log2(x)): undefined for x < 0 in GLSL, NaN here (log2 of a negative).
    check_expr(
        "pow(w.xxyy, vec4(2.0))", [=](auto, auto) { return glm::vec4(nan, nan, 4.0f, 4.0f); }, in,
        1e-6f);
    // pow(0, y > 0) = exp2(y * -inf) = 0.
    check_expr(
        "vec4(pow(w.z, 2.0))", [](auto, auto) { return glm::vec4(0.0f); }, in, 0, 0);
}

TEST(EdgeCases, IntegerDivisionAndModulo) {
    // GLSL ES 3.00 §5.9: integer division truncates toward zero. % with a
    // negative operand is undefined in GLSL; glslang emits SPIR-V's OpSMod,
    // whose result takes the sign of the divisor, and the ISA's IMOD does that.
    std::vector<LaneIn> in(16);
    const int a[16] = {7, -7, 7, -7, 0, 1, 100, -100, 5, 9, -9, 2147483, 6, -1, 13, 1};
    const int b[16] = {2, 2, -2, -2, 3, 1, 7, 7, 5, 4, 4, 13, 3, 5, -4, 1};
    for (int l = 0; l < 16; ++l) in[size_t(l)] = {{float(a[l]), float(b[l]), 0, 0}, {0, 0, 0, 0}};
    check_expr(
        "float(int(v.x) / int(v.y)), float(int(v.x) % int(v.y)), float(-int(v.x) / 3), 0",
        [](auto v, auto) {
            const int x = int(v.x), y = int(v.y);
            int m = x % y;
            if (m != 0 && ((m < 0) != (y < 0))) m += y;
            return glm::vec4(float(x / y), float(m), float(-x / 3), 0);
        },
        in, 0, 0, 300);
    check_expr(
        "float(uint(abs(v.x)) / uint(abs(v.y))), float(uint(abs(v.x)) % 3u), 0, 0",
        [](auto v, auto) {
            const unsigned x = unsigned(std::abs(v.x)), y = unsigned(std::abs(v.y));
            return glm::vec4(float(x / y), float(x % 3u), 0, 0);
        },
        in, 0, 0, 300);
}

TEST(EdgeCases, DivisionByZeroDoesNotTrap) {
    std::vector<LaneIn> in(16);
    for (auto& l : in) l = {{5, 0, -3, 0}, {0, 0, 0, 0}};
    // Undefined in GLSL; the ISA defines x / 0 = -1 (signed) and ~0 (unsigned).
    check_expr(
        "float(int(v.x) / int(v.y)), float(uint(v.x) / uint(v.y) == 0xffffffffu), 0, 1",
        [](auto, auto) { return glm::vec4(-1, 1, 0, 1); }, in, 0, 0, 300);
    // a / b is a * rcp(b): x / 0 is +-inf and 0 / 0 is NaN, as in IEEE 754.
    check_expr(
        "v.x / v.y, v.z / v.w, v.w / v.y, 1",
        [](auto, auto) {
            return glm::vec4(std::numeric_limits<float>::infinity(),
                             -std::numeric_limits<float>::infinity(),
                             std::numeric_limits<float>::quiet_NaN(), 1);
        },
        in, 0, 0);
}

TEST(EdgeCases, ExpLogSinPrecisionOverWideRanges) {
    // Relative error against double-precision references across many
    // magnitudes (the SFU computes these to the float's precision).
    std::vector<LaneIn> in(16);
    for (int l = 0; l < 16; ++l) {
        const float x = std::ldexp(1.37f, l - 8);  // 2^-8 .. 2^7
        in[size_t(l)] = {{x, -x, x * 100.0f, x * 0.01f}, {0, 0, 0, 0}};
    }
    check_expr(
        "exp2(v.x), exp2(v.y), log2(v.z), log2(v.w)",
        [](auto v, auto) {
            return glm::vec4(float(std::exp2(double(v.x))), float(std::exp2(double(v.y))),
                             float(std::log2(double(v.z))), float(std::log2(double(v.w))));
        },
        in, 2e-7f, 1e-7f);
    // exp(x) is exp2(x * log2(e)): the product's rounding error grows with
    // |x|, to about 5e-6 relative at x = 88 (where exp nears the float's
    // limit); the same lowering as GPUs and llvmpipe use.
    check_expr(
        "exp(v.x), log(v.z), 0, 0",
        [](auto v, auto) {
            return glm::vec4(float(std::exp(double(v.x))), float(std::log(double(v.z))), 0, 0);
        },
        in, 6e-6f, 1e-6f);
    // sin and cos over +-2^7 radians.
    check_expr(
        "sin(v.x), sin(v.y), cos(v.x), cos(v.z)",
        [](auto v, auto) {
            return glm::vec4(float(std::sin(double(v.x))), float(std::sin(double(v.y))),
                             float(std::cos(double(v.x))), float(std::cos(double(v.z))));
        },
        in, 0, 1e-6f);
}

// ---- control flow -------------------------------------------------------------

TEST(Divergence, NestedIfElseInLoopsWithBreakAndContinue) {
    // Lanes take different paths and leave the loop at different iterations;
    // each lane's result must equal a scalar evaluation.
    FragmentRun r(R"(precision highp float;
varying highp vec4 v;
void main() {
    float acc = 0.0;
    int n = int(v.x);
    for (int i = 0; i < 12; ++i) {
        if (i >= n) break;
        if (mod(float(i), 3.0) == 1.0) {
            continue;
        } else if (i > 6) {
            acc += 10.0;
        } else {
            if (v.y > 0.5) acc += float(i); else acc -= 1.0;
        }
        for (int j = 0; j < 4; ++j) {
            if (float(j) > v.z) break;
            acc += 0.25;
        }
    }
    gl_FragColor = vec4(acc, float(n), 0.0, 1.0);
})",
                  "varying highp vec4 v;");
    auto scalar = [](float x, float y, float z) {
        float acc = 0;
        int n = int(x);
        for (int i = 0; i < 12; ++i) {
            if (i >= n) break;
            if (std::fmod(float(i), 3.0f) == 1.0f)
                continue;
            else if (i > 6)
                acc += 10.0f;
            else if (y > 0.5f)
                acc += float(i);
            else
                acc -= 1.0f;
            for (int j = 0; j < 4; ++j) {
                if (float(j) > z) break;
                acc += 0.25f;
            }
        }
        return acc;
    };
    for (uint32_t l = 0; l < 16; ++l)
        r.input("v", l, {float(l % 13), (l % 3) ? 1.0f : 0.0f, float(l % 5) - 1.0f, 0});
    r.run();
    for (uint32_t l = 0; l < 16; ++l)
        EXPECT_EQ(r.color(l)[0], scalar(float(l % 13), (l % 3) ? 1.0f : 0.0f, float(l % 5) - 1.0f))
            << "lane " << l;
    // Divergent code runs more warp instructions than any single lane needs.
    EXPECT_GT(r.stats().warp_instructions.by_class[size_t(isa::OpClass::Branch)], 10u);
}

TEST(Divergence, DiscardRemovesOnlyTheLanesThatTakeIt) {
    FragmentRun r(R"(precision highp float;
varying highp vec4 v;
void main() {
    if (v.x > 0.5) discard;
    gl_FragColor = vec4(v.x);
})",
                  "varying highp vec4 v;");
    for (uint32_t l = 0; l < 16; ++l) r.input("v", l, {l % 2 ? 1.0f : 0.0f, 0, 0, 0});
    r.run();
    EXPECT_TRUE(r.program().discards);
    for (uint32_t l = 0; l < 16; ++l) EXPECT_EQ(r.killed(l), l % 2 == 1) << l;
}

// GLSL ES 3.00 §4.3.4 allows any index into an input array; the shader
// reads the element the lane's index chooses (each candidate interpolated,
// the chosen one kept), out of range being undefined.
TEST(Memory, DynamicallyIndexedFragmentInputArray) {
    FragmentRun r(
        "#version 300 es\nprecision highp float;\nin highp vec4 arr[3];\n"
        "flat in highp int i;\nout vec4 o;\n"
        "void main() { o = arr[i] + vec4(arr[2 - i].x); }\n",
        "out highp vec4 arr[3]; flat out highp int i;");
    for (uint32_t l = 0; l < 16; ++l) {
        std::vector<float> a;
        for (int e = 0; e < 3; ++e)
            for (int c = 0; c < 4; ++c) a.push_back(float(100 * e + 10 * c + int(l)));
        r.input("arr", l, a);
        r.input("i", l, {std::bit_cast<float>(int32_t(l % 3))});
    }
    r.run();
    for (uint32_t l = 0; l < 16; ++l) {
        const int i = int(l % 3);
        const auto got = r.color(l);
        for (int c = 0; c < 4; ++c)
            EXPECT_EQ(got[size_t(c)],
                      float(100 * i + 10 * c + int(l)) + float(100 * (2 - i) + int(l)))
                << "lane " << l << " component " << c;
    }
}

TEST(Memory, DynamicallyIndexedUniformAndLocalArrays) {
    FragmentRun r(R"(precision highp float;
varying highp vec4 v;
uniform vec4 table[4];
void main() {
    int i = int(v.x);
    float local[5];
    for (int k = 0; k < 5; ++k) local[k] = float(k * k);
    gl_FragColor = vec4(table[i].y, local[i + 1], table[3 - i].x, 1.0);
})",
                  "varying highp vec4 v;");
    r.uniform("table", {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16});
    for (uint32_t l = 0; l < 16; ++l) r.input("v", l, {float(l % 4), 0, 0, 0});
    r.run();
    for (uint32_t l = 0; l < 16; ++l) {
        const int i = int(l % 4);
        EXPECT_EQ(r.color(l)[0], float(4 * i + 2)) << l;
        EXPECT_EQ(r.color(l)[1], float((i + 1) * (i + 1))) << l;
        EXPECT_EQ(r.color(l)[2], float(4 * (3 - i) + 1)) << l;
    }
    EXPECT_GT(r.stats().warp_instructions.by_class[size_t(isa::OpClass::Memory)], 0u);
}

// GL 4.6 §7.6.2.2, std140 rule 7: "If the member is a row-major matrix with C
// columns and R rows, the matrix is stored identically to an array of R row
// vectors with C components each"; element (c, r) is at r * 16 + c * 4.
TEST(Memory, RowMajorBlockMatricesAreReadByRows) {
    FragmentRun r(R"(#version 310 es
precision highp float;
in highp vec4 v;
layout(std140, row_major) uniform B { mat2x3 m; vec4 after; };
layout(location = 0) out vec4 o;
layout(location = 1) out vec4 o1;
void main() {
    int i = int(v.x), j = int(v.y);
    o = vec4(m[1].xy, m[0][2], m[i][j]);
    o1 = vec4(m * vec2(1.0, 0.0), after.x);
})",
                  "out highp vec4 v;");
    std::vector<uint8_t> block(64, 0);
    for (uint32_t c = 0; c < 2; ++c)
        for (uint32_t row = 0; row < 3; ++row) {
            const float x = float(10 * c + row);
            std::memcpy(block.data() + row * 16 + c * 4, &x, 4);
        }
    const float after = 99.0f;
    std::memcpy(block.data() + 48, &after, 4);
    ASSERT_EQ(r.iface().blocks.size(), 1u);
    r.block(0, block);
    for (uint32_t l = 0; l < 16; ++l) r.input("v", l, {float(l % 2), float(l % 3), 0, 0});
    r.run();
    for (uint32_t l = 0; l < 16; ++l) {
        EXPECT_EQ(r.color(l), (test::Vec4{10, 11, 2, float(10 * (l % 2) + l % 3)})) << l;
        EXPECT_EQ(r.color(l, 1), (test::Vec4{0, 1, 2, 99})) << l;  // column 0, then after
    }
}

// ---- derivatives, helper lanes and implicit LOD -------------------------------

TEST(Derivatives, QuadDifferencesIncludingAHelperLane) {
    // Lanes 4q+0..3 are the pixels (x, y), (x+1, y), (x, y+1), (x+1, y+1).
    FragmentRun r(R"(#extension GL_OES_standard_derivatives : enable
precision highp float;
varying highp vec4 v;
void main() { gl_FragColor = vec4(dFdx(v.x * v.x), dFdy(v.y * v.x), fwidth(v.x + v.y), 1.0); }
)",
                  "varying highp vec4 v;");
    for (uint32_t l = 0; l < 16; ++l) {
        const float x = float((l / 4) * 2 + (l & 1)), y = float(l & 2 ? 1 : 0);
        r.input("v", l, {x, y + 3.0f, 0, 0});
    }
    // Lane 3 of the first quad is a helper: outside the primitive, but it
    // still runs so its neighbours get derivatives.
    r.run(~0ull, 1ull << 3);
    EXPECT_TRUE(r.program().uses_derivatives);
    for (uint32_t q = 0; q < 4; ++q) {
        const float x0 = float(q * 2);
        for (uint32_t p = 0; p < 4; ++p) {
            const uint32_t l = q * 4 + p;
            // Coarse: every lane gets the top row's dx and the left column's dy.
            EXPECT_FLOAT_EQ(r.color(l)[0], (x0 + 1) * (x0 + 1) - x0 * x0) << l;
            EXPECT_FLOAT_EQ(r.color(l)[1], 4.0f * x0 - 3.0f * x0) << l;
            EXPECT_FLOAT_EQ(r.color(l)[2], 2.0f) << l;
        }
    }
}

TEST(Texture, OperandsReachTheTextureUnit) {
    // The echo sampler returns its coordinates, so each lookup form shows
    // which values the lowering passed (projection is done by the unit).
    FragmentRun r(R"(precision highp float;
varying highp vec4 v;
uniform sampler2D s;
uniform samplerCube c;
void main() {
    vec4 a = texture2D(s, v.xy);
    vec4 b = texture2DProj(s, v.xyz);
    vec4 d = textureCube(c, v.xyz, 1.5);
    gl_FragColor = vec4(a.x + a.y, b.x, b.z, d.z);
})",
                  "varying highp vec4 v;");
    for (uint32_t l = 0; l < 16; ++l) r.input("v", l, {float(l), 2.0f, 4.0f, 0});
    r.run();
    for (uint32_t l = 0; l < 16; ++l) {
        EXPECT_EQ(r.color(l)[0], float(l) + 2.0f) << l;
        EXPECT_EQ(r.color(l)[1], float(l)) << l;  // s of (s, t, q): the unit divides by q
        EXPECT_EQ(r.color(l)[2], 4.0f) << l;      // q, passed last
        EXPECT_EQ(r.color(l)[3], 4.0f) << l;      // the cube direction's z
    }
    EXPECT_EQ(r.sampler().requests, 3u);
    size_t cubes = 0, projs = 0, biased = 0;
    for (const auto& t : r.program().tex) {
        cubes += t.dim == isa::TexOperands::Cube;
        projs += t.proj;
        biased += t.lod == isa::TexOperands::Bias;
    }
    EXPECT_EQ(cubes, 1u);
    EXPECT_EQ(projs, 1u);
    EXPECT_EQ(biased, 1u);
}

TEST(Interpolation, FlatAndSmoothInputsUseTheirModes) {
    FragmentRun r(R"(#version 300 es
precision highp float;
flat in highp vec4 f;
in highp vec4 v;
out vec4 o;
void main() { o = vec4(f.x, v.x, 0.0, 1.0); })",
                  "flat out highp vec4 f; out highp vec4 v;");
    const auto& code = r.program().code;
    bool flat = false, smooth = false;
    for (const auto& in : code) {
        if (in.op != isa::Op::IPA) continue;
        if (in.flags & isa::kInterpFlat)
            flat = true;
        else
            smooth = true;
    }
    EXPECT_TRUE(flat);
    EXPECT_TRUE(smooth);
}

// ---- the shaders of the committed traces -------------------------------------

TEST(Isa, InstructionClassesAreAssigned) {
    EXPECT_EQ(isa::op_class(isa::Op::FMAD), isa::OpClass::Alu);
    EXPECT_EQ(isa::op_class(isa::Op::RSQ), isa::OpClass::Sfu);
    EXPECT_EQ(isa::op_class(isa::Op::SIN), isa::OpClass::Sfu);
    EXPECT_EQ(isa::op_class(isa::Op::TEX), isa::OpClass::Texture);
    EXPECT_EQ(isa::op_class(isa::Op::IPA), isa::OpClass::Interp);
    EXPECT_EQ(isa::op_class(isa::Op::IF), isa::OpClass::Branch);
    EXPECT_EQ(isa::op_class(isa::Op::LDU), isa::OpClass::Memory);
}
