// Execution of compiled shaders on the warp interpreter, against values
// computed independently on the CPU with GLM.

#include <gtest/gtest.h>

#include <cmath>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>

#include "support/shader_runner.hpp"

using namespace gpusim;
using test::FragmentRun;

namespace {
const char* kVaryings = "varying highp vec4 v;";
}

TEST(Exec, ArithmeticAndMatrices) {
    FragmentRun r(R"(precision highp float;
varying highp vec4 v;
uniform mat4 m;
uniform vec4 k;
void main() { gl_FragColor = m * v + k * v.x - vec4(dot(v, k)); })",
                  kVaryings);
    glm::mat4 m = glm::rotate(glm::mat4(1.0f), 0.7f, glm::vec3(0.3f, 0.5f, 0.8f));
    m[3] = glm::vec4(1, 2, 3, 1);
    std::vector<float> mv(&m[0][0], &m[0][0] + 16);
    r.uniform("m", mv);
    r.uniform("k", {0.5f, -1.0f, 2.0f, 0.25f});
    for (uint32_t l = 0; l < r.width(); ++l) r.input("v", l, {float(l), 1.0f - l, 0.5f * l, 1.0f});
    r.run();
    for (uint32_t l = 0; l < r.width(); ++l) {
        glm::vec4 v(float(l), 1.0f - l, 0.5f * l, 1.0f), k(0.5f, -1.0f, 2.0f, 0.25f);
        glm::vec4 want = m * v + k * v.x - glm::vec4(glm::dot(v, k));
        auto got = r.color(l);
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[size_t(c)], want[c], 1e-4f * (1 + std::fabs(want[c]))) << l << "." << c;
    }
}

TEST(Exec, DivergentLoopsMatchScalarEvaluation) {
    // Nested if/else inside a loop with break and continue, where lanes take
    // different paths and leave at different iterations.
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
    }
    gl_FragColor = vec4(acc, float(n), 0.0, 1.0);
})",
                  kVaryings);
    auto scalar = [](float x, float y) {
        float acc = 0;
        int n = int(x);
        for (int i = 0; i < 12; ++i) {
            if (i >= n) break;
            if (std::fmod(float(i), 3.0f) == 1.0f) continue;
            else if (i > 6) acc += 10.0f;
            else if (y > 0.5f) acc += float(i);
            else acc -= 1.0f;
        }
        return acc;
    };
    for (uint32_t l = 0; l < r.width(); ++l) r.input("v", l, {float(l % 13), (l % 3) ? 1.0f : 0.0f, 0, 0});
    r.run();
    for (uint32_t l = 0; l < r.width(); ++l)
        EXPECT_EQ(r.color(l)[0], scalar(float(l % 13), (l % 3) ? 1.0f : 0.0f)) << "lane " << l;
}
