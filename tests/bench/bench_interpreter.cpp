// The warp interpreter on real fragment shaders from the committed traces:
// lane-instructions per host second. Run: ./build/tests/bench/bench_interpreter

#include <benchmark/benchmark.h>

#include <filesystem>

#include "driver/gl_driver.hpp"
#include "func/pipeline.hpp"
#include "gcs/registers.hpp"
#include "isa/interpreter.hpp"

using namespace gpusim;

namespace {

// Replays a trace on the functional GPU and keeps, for each program, the
// uniform block of its first draw: the shaders run on the values the
// application really used (loop counts included).
struct Capture final : gcs::PacketSink {
    func::FunctionalGpu gpu{func::PipelineConfig{}};
    std::vector<gcs::ProgramPkt> programs;
    std::map<uint32_t, std::vector<uint8_t>> uniforms;  // by program id
    void packet(gcs::Packet&& p) override {
        if (auto* x = std::get_if<gcs::ProgramPkt>(&p)) programs.push_back(*x);
        if (std::holds_alternative<gcs::DrawPkt>(p)) {
            const auto& r = gpu.registers();
            const uint32_t id = r[gcs::REG_PROGRAM], size = r[gcs::REG_UNIFORM_SIZE];
            const uint64_t addr =
                uint64_t(r[gcs::REG_UNIFORM_ADDR_LO]) | uint64_t(r[gcs::REG_UNIFORM_ADDR_HI]) << 32;
            if (!uniforms.count(id) && size) {
                const uint8_t* u = gpu.memory().at(addr, size);
                uniforms[id].assign(u, u + size);
            }
        }
        gpu.packet(std::move(p));
    }
};

// Fragment inputs that vary smoothly across the warp, like a real primitive's.
struct Ramp final : isa::Interpolator {
    void interpolate(uint32_t slot, uint8_t, uint64_t mask, float* out) override {
        for (uint32_t l = 0; l < 64; ++l)
            if ((mask >> l) & 1) out[l] = 0.01f * float(l) + 0.1f * float(slot % 7) - 0.3f;
    }
};

struct Flat final : isa::TextureSampler {
    void sample(const Request& r, float* const out[4]) override {
        for (uint32_t c = 0; c < 4; ++c)
            for (uint32_t l = 0; l < r.width; ++l) out[c][l] = r.coord[0][l] * 0.5f + 0.25f;
    }
    void size(uint32_t, int32_t, uint32_t out[3]) override {
        out[0] = out[1] = 256;
        out[2] = 1;
    }
    uint32_t levels(uint32_t) override { return 9; }
};

const isa::Program* fragment_shader(const std::string& trace, size_t program_index,
                                    std::vector<uint8_t>& uniforms) {
    static std::map<std::string, std::unique_ptr<Capture>> cache;
    auto& c = cache[trace];
    if (!c) {
        c = std::make_unique<Capture>();
        driver::DriverOptions o;
        driver::replay_trace((std::filesystem::path(GPUSIM_SOURCE_DIR) / "traces" / trace).string(),
                             *c, o);
    }
    const gcs::ProgramPkt& p = c->programs.at(program_index);
    uniforms = c->uniforms.count(p.id) ? c->uniforms[p.id] : std::vector<uint8_t>(16, 0);
    return func::ProgramCache::get(p).stage(shader::Stage::Fragment);
}

void run_shader(benchmark::State& state, const std::string& trace, size_t program, uint32_t width) {
    std::vector<uint8_t> uniforms;
    const isa::Program* fs = fragment_shader(trace, program, uniforms);
    isa::Warp w;
    w.prepare(*fs, width);
    w.lanes = width == 64 ? ~0ull : (1ull << width) - 1;
    w.quads = true;
    Ramp interp;
    Flat tex;
    w.interp = &interp;
    w.sampler = &tex;
    // gl_FragCoord across a 2-quad-high strip of pixels.
    if (const isa::IoVar* fc = fs->input(isa::Builtin::FragCoord))
        for (uint32_t l = 0; l < width; ++l) {
            w.freg(fc->regs[0])[l] = 100.5f + float((l / 4) * 2 + (l & 1));
            w.freg(fc->regs[1])[l] = 60.5f + float((l >> 1) & 1);
            w.freg(fc->regs[2])[l] = 0.5f;
            w.freg(fc->regs[3])[l] = 1.0f;
        }
    w.uniforms = uniforms.data();
    w.uniform_bytes = static_cast<uint32_t>(uniforms.size());
    uint64_t lanes = 0;
    for (auto _ : state) {
        w.stats = {};
        isa::run(*fs, w);
        lanes += w.stats.lane_instructions;
        benchmark::DoNotOptimize(w.regs.data());
    }
    state.counters["lane_instr_per_s"] =
        benchmark::Counter(double(lanes), benchmark::Counter::kIsRate);
    state.counters["static_instr"] = double(fs->code.size());
}

}  // namespace

// ALU-heavy: glmark2's "function" and "loop" scenes are long arithmetic chains.
BENCHMARK_CAPTURE(run_shader, function_medium_w32,
                  "glmark2/function-fragment-complexity_medium-fragment-steps_5.trace", 0, 32);
BENCHMARK_CAPTURE(run_shader, function_medium_w16,
                  "glmark2/function-fragment-complexity_medium-fragment-steps_5.trace", 0, 16);
BENCHMARK_CAPTURE(run_shader, loop_w32,
                  "glmark2/loop-fragment-steps_5-fragment-uniform_true-vertex-steps_5.trace", 0,
                  32);
BENCHMARK_CAPTURE(run_shader, conditionals_w32,
                  "glmark2/conditionals-fragment-steps_5-vertex-steps_0.trace", 0, 32);
// Texture and lighting: terrain's ground shader and shading's phong.
BENCHMARK_CAPTURE(run_shader, terrain_w32, "glmark2/terrain.trace", 3, 32);
BENCHMARK_CAPTURE(run_shader, phong_w32, "glmark2/shading-shading_phong.trace", 0, 32);

BENCHMARK_MAIN();
