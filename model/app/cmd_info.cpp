// gpusim info TRACE: what a user wants to know before a long run.

#include <fmt/core.h>

#include <chrono>
#include <map>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "common/error.hpp"
#include "driver/gl_driver.hpp"
#include "gcs/stream.hpp"
#include "trace/parser.hpp"

namespace gpusim::app {

namespace {

std::string bytes_text(uint64_t b) {
    if (b >= 10ull << 20) return fmt::format("{:.1f} MiB", b / 1048576.0);
    if (b >= 10ull << 10) return fmt::format("{:.1f} KiB", b / 1024.0);
    return fmt::format("{} B", b);
}

int info_gcs(const std::string& path) {
    gcs::StreamReader r(path);
    gcs::Packet p;
    std::map<gcs::Op, uint64_t> ops;
    uint64_t frames = 0, draws = 0, bytes = 0;
    while (r.next(p)) {
        ++ops[gcs::op_of(p)];
        if (std::holds_alternative<gcs::PresentPkt>(p)) ++frames;
        if (std::holds_alternative<gcs::DrawPkt>(p)) ++draws;
        if (auto* w = std::get_if<gcs::WriteMemPkt>(&p)) bytes += w->data.size();
        if (auto* w = std::get_if<gcs::WriteSurfacePkt>(&p)) bytes += w->data.size();
    }
    fmt::print("command stream: {} (version {})\n", path, gcs::kStreamVersion);
    fmt::print("frames: {}\ndraws: {}\nbytes written to GPU memory: {}\npackets:\n", frames, draws,
               bytes_text(bytes));
    for (const auto& [op, n] : ops) fmt::print("  {:<16} {}\n", gcs::op_name(op), n);
    return 0;
}

int info(const std::string& path) {
    if (gcs::is_command_stream(path)) return info_gcs(path);
    const auto t0 = std::chrono::steady_clock::now();
    std::map<std::string, std::string> props;
    uint64_t file_size = 0, version = 0;
    {
        trace::Parser p(path);
        props = p.properties();
        file_size = p.file_size();
        version = p.version();
    }
    driver::NullSink sink;
    driver::DriverOptions opts;
    opts.allow_unsupported = true;
    // A progress line (on a terminal): frames read and how much of the file.
    Progress progress(false);
    const driver::DriverStats st =
        driver::replay_trace(path, sink, opts, [&](uint32_t frame, uint64_t bytes) {
            if (!progress.enabled()) return;
            const double secs =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            progress.show(fmt::format("gpusim info: frame {}, {} of {} read ({:.0f}%), {}",
                                      frame + 1, bytes_text(bytes), bytes_text(file_size),
                                      file_size ? 100.0 * double(bytes) / double(file_size) : 0.0,
                                      Progress::duration(secs)));
        });
    progress.done();
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    fmt::print("trace: {}\n", path);
    fmt::print("  {} on disk, apitrace format version {}", bytes_text(file_size), version);
    if (props.count("process.name")) fmt::print(", captured from {}", props.at("process.name"));
    fmt::print(
        "\n  {} calls, read and replayed through the driver in {:.3f} s ({:.1f} MB/s, {:.0f} "
        "calls/s)\n",
        st.calls, secs, file_size / secs / 1e6, st.calls / secs);

    uint64_t draws = 0, prims = 0, changes = 0;
    for (const auto& f : st.frames) {
        draws += f.draws;
        prims += f.primitives;
        changes += f.state_changes;
    }
    fmt::print("\nframes: {}   draws: {}   primitives submitted: {}   state changes: {}\n",
               st.frames.size(), draws, prims, changes);
    fmt::print("  {:>5} {:>8} {:>6} {:>6} {:>11} {:>11} {:>7} {:>9} {:>10} {:>10} {:>10} {:>10}\n",
               "frame", "calls", "draws", "clears", "vertices", "primitives", "changes",
               "tex binds", "vertex", "index", "texture", "uniform");
    auto row = [&](const std::string& name, const driver::FrameStats& f) {
        using gcs::Client;
        auto b = [&](Client c) { return bytes_text(f.upload_bytes[static_cast<size_t>(c)]); };
        fmt::print(
            "  {:>5} {:>8} {:>6} {:>6} {:>11} {:>11} {:>7} {:>9} {:>10} {:>10} {:>10} {:>10}\n",
            name, f.calls, f.draws, f.clears, f.vertices, f.primitives, f.state_changes,
            f.texture_binds, b(Client::Vertex), b(Client::Index), b(Client::Texture),
            b(Client::Uniform));
    };
    for (size_t i = 0; i < st.frames.size(); ++i) row(std::to_string(i), st.frames[i]);
    if (st.tail.calls) row("after", st.tail);

    fmt::print("\nbytes uploaded to GPU memory:");
    for (size_t c = 0; c < driver::kClients; ++c) {
        if (st.upload_bytes[c])
            fmt::print("  {} {}", gcs::client_name(static_cast<gcs::Client>(c)),
                       bytes_text(st.upload_bytes[c]));
    }
    fmt::print("\npeak GPU memory allocated: {}\n", bytes_text(st.gpu_memory_peak));

    fmt::print("\nprograms: {}   shaders compiled: {}\n", st.programs.size(), st.shaders_compiled);
    for (const auto& p : st.programs) {
        std::string shaders;
        for (const auto& s : p.shaders) shaders += (shaders.empty() ? "" : ", ") + s;
        fmt::print(
            "  program {} (linked at call {}): {}; {} uniforms, {} samplers, {} attributes, "
            "{}-byte uniform block\n",
            p.app_id, p.link_call, shaders, p.uniforms, p.samplers, p.attributes,
            p.uniform_block_bytes);
    }

    fmt::print("\nrender targets: {}\n", st.render_targets.size());
    for (const auto& [name, rt] : st.render_targets)
        fmt::print("  {}: {}x{} {}\n", name, rt.width, rt.height, gcs::format_info(rt.format).name);

    if (st.unsupported.empty()) {
        fmt::print("\nunsupported calls: none\n");
    } else {
        fmt::print("\nunsupported calls: {}\n", st.unsupported.size());
        for (const auto& [name, u] : st.unsupported)
            fmt::print("  {}: {} times, first at call {}: {}\n    {}\n", name, u.count,
                       u.first_call, u.why, u.first_text);
    }
    if (!st.gl_errors.empty()) {
        fmt::print("\ncalls GL rejects (ignored, as GL ignores them):\n");
        for (const auto& [what, n] : st.gl_errors) fmt::print("  {}: {}\n", what, n);
    }
    if (!st.undefined.empty()) {
        fmt::print(
            "\ndraws whose results GL leaves undefined (drawn, the missing data read as zeros):\n");
        for (const auto& [what, n] : st.undefined) fmt::print("  {}: {}\n", what, n);
    }
    return 0;
}

}  // namespace

Runner add_info(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "info",
        "Summarize a trace: frames, draws, programs, uploads, render targets, unsupported calls");
    auto path = std::make_shared<std::string>();
    cmd->add_option("trace", *path, "apitrace .trace file (or a .gcs command stream)")->required();
    return [path] { return info(*path); };
}

}  // namespace gpusim::app
