// What every scene program shares: errors, shader compilation, 4x4 matrix
// products and a hash for deterministic pseudo-random values. Include it
// after the GL header the scene uses (GLES2/gl2.h or GL/glcorearb.h: they
// declare the same shader functions).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace scene {

// The program's name in error messages; main() sets it first.
inline const char* program_name = "scene";

[[noreturn]] inline void die(const char* what) {
    std::fprintf(stderr, "%s: %s\n", program_name, what);
    std::exit(1);
}

inline GLuint shader(GLenum type, const char* src) {
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        std::fprintf(stderr, "%s\n", log);
        die("shader did not compile");
    }
    return s;
}

// out = a * b, column-major 4x4 (out may be a or b).
inline void mul(float* out, const float* a, const float* b) {
    float r[16];
    for (int c = 0; c < 4; ++c)
        for (int row = 0; row < 4; ++row) {
            float acc = 0;
            for (int k = 0; k < 4; ++k) acc += a[k * 4 + row] * b[c * 4 + k];
            r[c * 4 + row] = acc;
        }
    std::memcpy(out, r, sizeof r);
}

// A deterministic hash of x in [0, 1).
inline float hash(unsigned x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return static_cast<float>(x & 0xffffff) / 16777216.0f;
}

}  // namespace scene
