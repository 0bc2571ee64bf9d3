#pragma once

// Draws with the real driver and the functional GPU from hand-made GL calls:
// an EGL window, programs, buffers, uniforms and a float render target that
// tests read back exactly.

#include <EGL/egl.h>
#include <GLES2/gl2.h>
#include <GLES3/gl32.h>

#include <cstring>

#include "driver/gl_driver.hpp"
#include "func/pipeline.hpp"
#include "func/texel.hpp"
#include "support/calls.hpp"

namespace gpusim::test {

class GlScene {
  public:
    // A w x h window; with window_samples, of a config chosen for EGL_SAMPLES;
    // an OpenGL ES context, or with `desktop` an OpenGL one.
    explicit GlScene(uint32_t w = 64, uint32_t h = 64, int window_samples = 0, bool desktop = false)
        : w_(w), h_(h), gpu_(func::PipelineConfig{}, &frames_), tee_{gpu_, targets_}, drv_(tee_) {
        call("eglBindAPI", {Calls::u(desktop ? EGL_OPENGL_API : EGL_OPENGL_ES_API)}, Calls::u(1));
        if (window_samples)
            call("eglChooseConfig",
                 {Calls::ptr(1),
                  Calls::arr(Calls::i(EGL_SAMPLES), Calls::i(window_samples), Calls::i(EGL_NONE)),
                  Calls::arr(Calls::ptr(2)), Calls::i(1), Calls::arr(Calls::i(1))},
                 Calls::u(1));
        call("eglCreateWindowSurface", {Calls::ptr(1), Calls::ptr(2), Calls::u(3), Calls::arr()},
             Calls::ptr(0x50));
        call("eglCreateContext", {Calls::ptr(1), Calls::ptr(2), Calls::null(), Calls::arr()},
             Calls::ptr(0x60));
        call("eglMakeCurrent",
             {Calls::ptr(1), Calls::ptr(0x50), Calls::ptr(0x50), Calls::ptr(0x60)}, Calls::u(1));
        drv_.call(c_.make("glViewport",
                          {Calls::i(0), Calls::i(0), Calls::i(int(w)), Calls::i(int(h))},
                          std::nullopt, trace::Call::Fake));
    }

    // A w x h GLX window of a config with an accumulation buffer
    // (GLX_ACCUM_*_SIZE 16) and an OpenGL compatibility context.
    struct GlxAccum {};
    GlScene(GlxAccum, uint32_t w, uint32_t h)
        : w_(w), h_(h), gpu_(func::PipelineConfig{}, &frames_), tee_{gpu_, targets_}, drv_(tee_) {
        call("glXChooseFBConfig",
             {Calls::ptr(1), Calls::i(0),
              Calls::arr(Calls::i(8), Calls::i(8), Calls::i(14), Calls::i(16), Calls::i(15),
                         Calls::i(16), Calls::i(16), Calls::i(16), Calls::i(17), Calls::i(16),
                         Calls::i(0)),
              Calls::arr(Calls::i(1))},
             Calls::arr(Calls::ptr(0x70)));
        call("glXCreateNewContext",
             {Calls::ptr(1), Calls::ptr(0x70), Calls::i(0x8014), Calls::null(), Calls::u(1)},
             Calls::ptr(0x60));
        call("glXMakeCurrent", {Calls::ptr(1), Calls::u(0x80), Calls::ptr(0x60)}, Calls::u(1));
        drv_.call(c_.make("glViewport",
                          {Calls::i(0), Calls::i(0), Calls::i(int(w)), Calls::i(int(h))},
                          std::nullopt, trace::Call::Fake));
    }

    void call(const std::string& name, std::vector<trace::Value> args,
              std::optional<trace::Value> ret = std::nullopt) {
        drv_.call(c_.make(name, std::move(args), std::move(ret)));
    }

    // Renders into an RGBA32F texture from now on.
    void float_target() {
        call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(90))});
        call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(90)});
        call("glTexImage2D",
             {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(w_), Calls::i(h_),
              Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_FLOAT), Calls::null()});
        call("glGenFramebuffers", {Calls::i(1), Calls::arr(Calls::u(91))});
        call("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(91)});
        call("glFramebufferTexture2D", {Calls::u(GL_FRAMEBUFFER), Calls::u(GL_COLOR_ATTACHMENT0),
                                        Calls::u(GL_TEXTURE_2D), Calls::u(90), Calls::i(0)});
    }

    uint32_t program(const std::string& vs, const std::string& fs,
                     const std::map<std::string, uint32_t>& attribs) {
        return program({{GL_VERTEX_SHADER, vs}, {GL_FRAGMENT_SHADER, fs}}, attribs);
    }
    // Any stages: (shader type, source) pairs.
    uint32_t program(const std::vector<std::pair<uint32_t, std::string>>& stages,
                     const std::map<std::string, uint32_t>& attribs) {
        const uint32_t p = next_ + uint32_t(stages.size());
        for (size_t k = 0; k < stages.size(); ++k) {
            const uint32_t sh = next_ + uint32_t(k);
            call("glCreateShader", {Calls::u(stages[k].first)}, Calls::u(sh));
            call("glShaderSource", {Calls::u(sh), Calls::i(1),
                                    Calls::arr(Calls::s(stages[k].second)), Calls::null()});
            call("glCompileShader", {Calls::u(sh)});
        }
        call("glCreateProgram", {}, Calls::u(p));
        for (size_t k = 0; k < stages.size(); ++k)
            call("glAttachShader", {Calls::u(p), Calls::u(next_ + uint32_t(k))});
        for (const auto& [n, l] : attribs)
            call("glBindAttribLocation", {Calls::u(p), Calls::u(l), Calls::s(n)});
        call("glLinkProgram", {Calls::u(p)});
        call("glUseProgram", {Calls::u(p)});
        next_ += uint32_t(stages.size()) + 1;
        return p;
    }

    // Client-side float attribute array for the next draw.
    void attrib(uint32_t index, uint32_t comps, const std::vector<float>& data) {
        std::vector<uint8_t> bytes(data.size() * 4);
        std::memcpy(bytes.data(), data.data(), bytes.size());
        call("glEnableVertexAttribArray", {Calls::u(index)});
        call("glVertexAttribPointer", {Calls::u(index), Calls::i(comps), Calls::u(GL_FLOAT),
                                       Calls::u(0), Calls::i(0), Calls::blob(bytes)});
    }

    void uniform_matrix(uint32_t program, const std::string& name, const float* m) {
        call("glGetUniformLocation", {Calls::u(program), Calls::s(name)}, Calls::i(40 + next_loc_));
        call("glUniformMatrix4fv", {Calls::i(40 + next_loc_), Calls::i(1), Calls::u(0),
                                    Calls::floats(std::vector<float>(m, m + 16))});
        ++next_loc_;
    }

    void draw_arrays(uint32_t mode, int first, int count) {
        call("glDrawArrays", {Calls::u(mode), Calls::i(first), Calls::i(count)});
    }

    // The colour render target's texel (x, y), GL window coordinates (in
    // `layer` of a layered target).
    func::RGBA pixel(uint32_t x, uint32_t y, uint32_t layer = 0) {
        const gcs::SurfaceDesc& s = targets_.color;
        return func::decode(s.format,
                            gpu_.memory().at(s.layer_address(layer) + s.layout().offset(x, y), 16));
    }
    // The depth/stencil target's depth and stencil index at (x, y).
    std::pair<float, uint8_t> depth_stencil(uint32_t x, uint32_t y, uint32_t layer = 0) {
        const gcs::SurfaceDesc& s = targets_.depth;
        const uint8_t* p = gpu_.memory().at(s.layer_address(layer) + s.layout().offset(x, y), 4);
        return {func::read_depth(s.format, p), func::read_stencil(s.format, p)};
    }
    func::FunctionalGpu& gpu() { return gpu_; }
    const gcs::RenderTargetsPkt& targets() const { return targets_; }
    // From now on draws reach the GPU's state but are not run: held() has
    // them, for a test that runs one through the timing model's blocks.
    void hold_draws() { tee_.hold = true; }
    const std::vector<gcs::DrawPkt>& held() const { return tee_.held; }
    void swap() { call("eglSwapBuffers", {Calls::ptr(1), Calls::ptr(0x50)}, Calls::u(1)); }
    // The frames presented (eglSwapBuffers), rows top to bottom.
    const std::vector<func::Image>& frames() const { return frames_.images; }
    const driver::DriverStats& stats() const { return drv_.stats(); }
    uint32_t width() const { return w_; }
    uint32_t height() const { return h_; }

  private:
    // Passes packets to the GPU, remembering the current render targets
    // (and, when holding, keeping draws back).
    struct Tee final : gcs::PacketSink {
        gcs::PacketSink& next;
        gcs::RenderTargetsPkt& targets;
        bool hold = false;
        std::vector<gcs::DrawPkt> held;
        Tee(gcs::PacketSink& n, gcs::RenderTargetsPkt& t) : next(n), targets(t) {}
        void packet(gcs::Packet&& p) override {
            if (auto* rt = std::get_if<gcs::RenderTargetsPkt>(&p)) targets = *rt;
            if (auto* d = std::get_if<gcs::DrawPkt>(&p); d && hold) {
                held.push_back(*d);
                return;
            }
            next.packet(std::move(p));
        }
    };

    struct Frames final : func::FrameSink {
        std::vector<func::Image> images;
        void frame(uint32_t, func::Image img) override { images.push_back(std::move(img)); }
    };

    uint32_t w_, h_;
    Frames frames_;
    Calls c_;
    gcs::RenderTargetsPkt targets_;
    func::FunctionalGpu gpu_;
    Tee tee_;
    driver::GlDriver drv_;
    uint32_t next_ = 1, next_loc_ = 0;
};

}  // namespace gpusim::test
