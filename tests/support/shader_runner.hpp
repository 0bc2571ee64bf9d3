#pragma once

// Runs a fragment shader on one warp of hand-made lanes: each lane gets its
// own values for the shader's inputs, uniforms are set by name, and a
// reference sampler answers texture lookups. Used to check the compiler and
// interpreter against values computed independently with GLM.

#include <GLES3/gl32.h>

#include <array>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "isa/interpreter.hpp"
#include "shader/frontend.hpp"
#include "shader/lower.hpp"

namespace gpusim::test {

using Vec4 = std::array<float, 4>;

// Per lane, per input slot (location * 4 + component).
struct LaneInputs final : isa::Interpolator {
    std::vector<std::map<uint32_t, float>> lanes;
    void interpolate(uint32_t slot, uint8_t, uint64_t mask, float* out) override {
        for (size_t l = 0; l < lanes.size(); ++l) {
            if (!((mask >> l) & 1)) continue;
            auto it = lanes[l].find(slot);
            out[l] = it == lanes[l].end() ? 0.0f : it->second;
        }
    }
};

// Samples a function of the coordinates instead of a texture: (s, t, r, q)
// is returned as the colour, so tests can see which coordinates arrived.
struct EchoSampler final : isa::TextureSampler {
    uint64_t requests = 0;
    std::vector<Request> seen;
    void sample(const Request& r, float* const out[4]) override {
        ++requests;
        for (uint32_t l = 0; l < r.width; ++l) {
            if (!((r.mask >> l) & 1)) continue;
            for (uint32_t c = 0; c < 4; ++c) out[c][l] = c < r.num_coords ? r.coord[c][l] : 1.0f;
        }
    }
    void size(uint32_t, int32_t lod, uint32_t out[3]) override {
        out[0] = 64u >> lod;
        out[1] = 32u >> lod;
        out[2] = 16u >> lod;
    }
    uint32_t levels(uint32_t) override { return 7; }  // a 64 x 32 chain
};

class FragmentRun {
  public:
    // `fs` is a GLSL ES 1.00 (or #version 300/310 es) fragment shader. A
    // pass-through vertex shader declares the same varyings.
    FragmentRun(const std::string& fs, const std::string& varyings_decl, uint32_t width = 16)
        : width_(width) {
        std::string vs =
            varyings_decl + "\nattribute vec4 pos;\nvoid main() { gl_Position = pos; }\n";
        bool es3 = fs.rfind("#version 3", 0) == 0;
        if (es3)
            vs = fs.substr(0, fs.find('\n') + 1) + varyings_decl +
                 "\nin vec4 pos;\nvoid main() { gl_Position = pos; }\n";
        linked_ = shader::link_program(
            {{shader::Stage::Vertex, vs, "vs"}, {shader::Stage::Fragment, fs, "fs"}}, {},
            shader::Dialect::ES);
        native_ = shader::compile_native(linked_, "test");
        fsp_ = native_.stage(shader::Stage::Fragment);
        uniforms_.assign(std::max(16u, linked_.iface.default_block_size), 0);
        inputs_.lanes.resize(width);
    }

    const isa::Program& program() const { return *fsp_; }
    const shader::ProgramInterface& iface() const { return linked_.iface; }

    // Sets varying `name` (location from the vertex shader) for `lane`.
    void input(const std::string& name, uint32_t lane, const std::vector<float>& v) {
        const isa::Program* vsp = native_.stage(shader::Stage::Vertex);
        for (const auto& o : vsp->outputs) {
            if (o.name != name) continue;
            for (size_t c = 0; c < v.size(); ++c)
                inputs_.lanes[lane][o.location * 4 + uint32_t(c % o.components) +
                                    4 * uint32_t(c / o.components)] = v[c];
            return;
        }
        throw Error("no varying " + name);
    }
    void uniform(const std::string& name, const std::vector<float>& v) {
        for (const auto& u : linked_.iface.uniforms) {
            if (u.name != name) continue;
            const uint32_t cols = shader::gl_type_columns(u.gl_type),
                           rows = shader::gl_type_components(u.gl_type);
            for (size_t i = 0; i < v.size(); ++i) {
                const uint32_t e = uint32_t(i / (cols * rows)), rem = uint32_t(i % (cols * rows));
                const uint32_t c = rem / rows, r = rem % rows;
                std::memcpy(
                    uniforms_.data() + u.offset + e * u.array_stride + c * u.matrix_stride + r * 4,
                    &v[i], 4);
            }
            return;
        }
        throw Error("no uniform " + name);
    }
    void uniform_int(const std::string& name, const std::vector<int32_t>& v) {
        for (const auto& u : linked_.iface.uniforms) {
            if (u.name != name) continue;
            for (size_t i = 0; i < v.size(); ++i)
                std::memcpy(uniforms_.data() + u.offset + i * u.array_stride, &v[i], 4);
            return;
        }
        throw Error("no uniform " + name);
    }

    // The contents of uniform block `index` (its order in iface().blocks).
    void block(size_t index, std::vector<uint8_t> bytes) {
        if (index >= blocks_.size()) throw Error("block index out of range");
        blocks_[index] = std::move(bytes);
    }

    // Runs the warp; `lanes` selects the lanes with work, `helpers` those
    // that only help derivatives.
    void run(uint64_t lanes = ~0ull, uint64_t helpers = 0) {
        warp_.prepare(*fsp_, width_);
        warp_.lanes = lanes & (width_ == 64 ? ~0ull : (1ull << width_) - 1);
        warp_.helpers = helpers;
        warp_.quads = true;
        warp_.uniforms = uniforms_.data();
        warp_.uniform_bytes = static_cast<uint32_t>(uniforms_.size());
        for (size_t b = 0; b < blocks_.size(); ++b) {
            warp_.blocks[b] = blocks_[b].empty() ? nullptr : blocks_[b].data();
            warp_.block_bytes[b] = static_cast<uint32_t>(blocks_[b].size());
        }
        warp_.sampler = &sampler_;
        warp_.interp = &inputs_;
        isa::run(*fsp_, warp_);
    }

    Vec4 color(uint32_t lane, uint32_t location = 0) const {
        for (const auto& o : fsp_->outputs) {
            if (o.builtin != isa::Builtin::None || o.location != location) continue;
            Vec4 v{0, 0, 0, 0};
            for (size_t c = 0; c < o.regs.size() && c < 4; ++c) {
                uint32_t bits = warp_.reg(o.regs[c])[lane];
                std::memcpy(&v[c], &bits, 4);
            }
            return v;
        }
        throw Error("no colour output");
    }
    bool killed(uint32_t lane) const { return (warp_.killed >> lane) & 1; }
    const isa::ExecStats& stats() const { return warp_.stats; }
    EchoSampler& sampler() { return sampler_; }
    uint32_t width() const { return width_; }

  private:
    uint32_t width_;
    shader::LinkedProgram linked_;
    shader::NativeProgram native_;
    const isa::Program* fsp_ = nullptr;
    std::vector<uint8_t> uniforms_;
    std::array<std::vector<uint8_t>, 8> blocks_;
    LaneInputs inputs_;
    EchoSampler sampler_;
    isa::Warp warp_;
};

}  // namespace gpusim::test
