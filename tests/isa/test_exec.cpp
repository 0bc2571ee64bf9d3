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
        fs = "#version 300 es\nprecision highp float;\nin highp vec4 v;\nin highp vec4 w;\nout "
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

// ---- edge cases the specifications define ------------------------------------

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
