// gpusim shader TRACE: each program's GLSL, its native ISA, and its
// instruction mix. The view shader writers use.

#include <fmt/core.h>

#include "app/commands.hpp"
#include "common/error.hpp"
#include "driver/gl_driver.hpp"
#include "func/pipeline.hpp"
#include "gcs/stream.hpp"
#include "shader/lower.hpp"

namespace gpusim::app {

namespace {

struct ProgramCollector final : gcs::PacketSink {
    std::vector<gcs::ProgramPkt> programs;
    func::FunctionalGpu* gpu = nullptr;  // also runs the stream, for --stats
    void packet(gcs::Packet&& p) override {
        if (auto* prog = std::get_if<gcs::ProgramPkt>(&p)) programs.push_back(*prog);
        if (gpu) gpu->packet(std::move(p));
    }
};

// Dynamic instruction counts of one program's stage, summed over its draws.
void print_dynamic(const func::FunctionalGpu& gpu, uint32_t id, bool vertex) {
    uint64_t draws = 0, lanes = 0, invocations = 0;
    std::array<uint64_t, isa::kNumClasses> cls{};
    for (const auto& d : gpu.draws()) {
        if (d.program != id) continue;
        ++draws;
        const auto& c = d.counters;
        using isa::OpClass;
        auto add = [&](OpClass k, uint64_t v) { cls[size_t(k)] += v; };
        if (vertex) {
            add(OpClass::Alu, c.vs_alu), add(OpClass::Sfu, c.vs_sfu),
                add(OpClass::Texture, c.vs_texture);
            add(OpClass::Branch, c.vs_branch), add(OpClass::Memory, c.vs_memory);
            lanes += c.vs_lane_instructions;
            invocations += c.vs_invocations;
        } else {
            add(OpClass::Alu, c.ps_alu), add(OpClass::Sfu, c.ps_sfu),
                add(OpClass::Texture, c.ps_texture);
            add(OpClass::Interp, c.ps_interp), add(OpClass::Branch, c.ps_branch),
                add(OpClass::Memory, c.ps_memory);
            lanes += c.ps_lane_instructions;
            invocations += c.ps_invocations + c.ps_helpers;
        }
    }
    uint64_t total = 0;
    for (auto v : cls) total += v;
    fmt::print("    dynamic, over {} draws: {} warp instructions:", draws, total);
    for (size_t k = 0; k < isa::kNumClasses; ++k)
        if (cls[k]) fmt::print(" {} {}", isa::class_name(static_cast<isa::OpClass>(k)), cls[k]);
    fmt::print("; {} lane instructions for {} invocations ({:.1f} each)\n", lanes, invocations,
               invocations ? double(lanes) / double(invocations) : 0.0);
}

void print_mix(const isa::InstrMix& mix) {
    fmt::print("    {} instructions:", mix.total());
    for (size_t c = 0; c < isa::kNumClasses; ++c)
        if (mix.by_class[c])
            fmt::print(" {} {}", isa::class_name(static_cast<isa::OpClass>(c)), mix.by_class[c]);
    fmt::print("\n");
}

}  // namespace

shader::NativeProgram compile_packet(const gcs::ProgramPkt& p) {
    std::vector<shader::ShaderSource> srcs;
    for (const auto& s : p.shaders)
        srcs.push_back({static_cast<shader::Stage>(s.stage), s.source, s.label});
    std::map<std::string, uint32_t> bindings;
    for (const auto& b : p.attrib_bindings) bindings[b.name] = b.location;
    auto linked = shader::link_program(srcs, bindings, static_cast<shader::Dialect>(p.dialect));
    return shader::compile_native(linked, fmt::format("program {}", p.id));
}

Runner add_shader(CLI::App& app) {
    auto* cmd =
        app.add_subcommand("shader", "Print each program's GLSL, native ISA and instruction mix");
    struct Opts {
        std::string trace;
        int program = -1;
        bool no_source = false;
        bool stats = false;
    };
    auto o = std::make_shared<Opts>();
    cmd->add_option("trace", o->trace, "apitrace .trace or .gcs file")->required();
    cmd->add_option("--program", o->program, "only this program (the number gpusim shader prints)");
    cmd->add_flag("--no-source", o->no_source, "leave out the GLSL");
    cmd->add_flag("--stats", o->stats,
                  "also run the trace and print each program's dynamic instruction mix");
    return [o] {
        ProgramCollector c;
        std::unique_ptr<func::FunctionalGpu> gpu;
        if (o->stats) {
            gpu = std::make_unique<func::FunctionalGpu>(func::PipelineConfig{});
            c.gpu = gpu.get();
        }
        if (gcs::is_command_stream(o->trace)) {
            gcs::StreamReader r(o->trace);
            gcs::Packet p;
            while (r.next(p)) c.packet(std::move(p));
        } else {
            driver::DriverOptions opts;
            opts.allow_unsupported = true;
            driver::replay_trace(o->trace, c, opts);
        }
        for (const auto& p : c.programs) {
            if (o->program >= 0 && uint32_t(o->program) != p.id) continue;
            fmt::print("==== program {} ====\n", p.id);
            shader::NativeProgram np = compile_packet(p);
            for (const auto& s : p.shaders) {
                const auto stage = static_cast<shader::Stage>(s.stage);
                fmt::print("\n--- {} ({} shader) ---\n", s.label, shader::stage_name(stage));
                if (!o->no_source) fmt::print("{}\n", s.source);
                const isa::Program* isa = np.stage(stage);
                if (!isa) continue;
                fmt::print("  native ISA: {} registers ({} constants), {} uniform bytes{}{}\n",
                           isa->allocated_regs(), isa->consts.size(), isa->uniform_bytes,
                           isa->discards ? ", discards" : "",
                           isa->writes_depth ? ", writes depth" : "");
                print_mix(isa->static_mix());
                if (gpu && (stage == shader::Stage::Vertex || stage == shader::Stage::Fragment))
                    print_dynamic(*gpu, p.id, stage == shader::Stage::Vertex);
                fmt::print("{}", isa::disassemble(*isa));
            }
            fmt::print("\n");
        }
        return 0;
    };
}

}  // namespace gpusim::app
