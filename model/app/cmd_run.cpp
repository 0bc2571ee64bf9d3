// gpusim run TRACE --out DIR: replays a capture (or a .gcs command stream)
// on the GPU model, writing its frames and its report.

#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <set>

#include "app/commands.hpp"
#include "app/frames.hpp"
#include "app/progress.hpp"
#include "app/report.hpp"
#include "app/simulation.hpp"
#include "common/error.hpp"
#include "driver/gl_driver.hpp"
#include "func/pipeline.hpp"
#include "gcs/stream.hpp"
#include "gpu/gpu.hpp"
#include "shader/program_cache.hpp"

namespace gpusim::app {

namespace fs = std::filesystem;

namespace {

std::vector<uint32_t> parse_frames(const std::string& list) {
    std::vector<uint32_t> out;
    if (list.empty()) return out;
    size_t at = 0;
    while (at <= list.size()) {
        size_t comma = list.find(',', at);
        std::string part =
            list.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
        try {
            size_t dash = part.find('-');
            if (dash == std::string::npos) {
                out.push_back(static_cast<uint32_t>(std::stoul(part)));
            } else {
                uint32_t a = static_cast<uint32_t>(std::stoul(part.substr(0, dash)));
                uint32_t b = static_cast<uint32_t>(std::stoul(part.substr(dash + 1)));
                if (b < a || b - a > 1000000) throw std::invalid_argument("range");
                for (uint32_t f = a; f <= b; ++f) out.push_back(f);
            }
        } catch (const std::exception&) {
            fail("--frames '{}': expected frame numbers and ranges like 0,2,5-7", list);
        }
        if (comma == std::string::npos) break;
        at = comma + 1;
    }
    return out;
}

// Writes the frames the user asked for and stops the run after the last one.
struct FrameWriter final : func::FrameSink {
    // PNGs are encoded on a thread of their own when the run has more than one.
    explicit FrameWriter(bool background) : files(background) {}
    ImageWriter files;
    fs::path dir;
    std::set<uint32_t> wanted;
    bool none = false;  // --frames none
    uint32_t written = 0;
    // Progress: frames done of the total (known after the driver's pass),
    // draws so far, ETA.
    Progress* progress = nullptr;
    const func::FunctionalGpu* gpu = nullptr;
    size_t total_frames = 0;
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    uint32_t seen = 0;
    void progress_frame() {
        ++seen;
        if (progress && progress->enabled()) {
            const double el =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::string line = total_frames ? fmt::format("frame {} of {}", seen, total_frames)
                                            : fmt::format("frame {}", seen);
            if (gpu) line += fmt::format(", {} draws", gpu->draws().size());
            if (total_frames && seen < total_frames)
                line += fmt::format(", ETA {}",
                                    Progress::duration(el / seen * double(total_frames - seen)));
            progress->show(line, seen == total_frames);
        }
    }
    bool wants(uint32_t index) const override {
        return !none && (wanted.empty() || wanted.count(index));
    }
    void frame(uint32_t index, func::Image img) override {
        progress_frame();
        files.write((dir / frame_name(index)).string(), std::move(img));
        ++written;
    }
    void not_read(uint32_t index) override { progress_frame(); }
    fs::path snapshot_dir;
    uint64_t snapshots = 0;
    void snapshot(uint64_t call_no, func::Image img) override {
        if (snapshot_dir.empty()) return;
        files.write((snapshot_dir / snapshot_name(call_no)).string(), std::move(img));
        ++snapshots;
    }
};

}  // namespace

void ConfigOptions::add(CLI::App* cmd) {
    cmd->add_option(
        "-c,--config", file, "GPU config: a YAML file or a built-in name (" + [] {
            std::string n;
            for (const auto& k : config::config_names())
                if (k.rfind("dram/", 0) != 0) n += (n.empty() ? "" : ", ") + k;
            return n;
        }() + "); default: the embedded default");
    cmd->add_option("--set", sets,
                    "override a parameter, key=value (repeatable; gpusim config --list shows them)")
        ->allow_extra_args(false);
}

config::GpuConfig ConfigOptions::build() const {
    config::GpuConfig c = config::defaults();
    if (!file.empty()) config::load(c, file);
    for (const auto& a : sets) config::set(c, a);
    return c;
}

Runner add_run(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "run", "Replay a trace on the GPU model: frames as PNG, report.json and a summary");
    struct Opts {
        std::string trace, out, frames, fidelity, sampling, sample_frames, snapshot;
        bool allow_unsupported = false, quiet = false, topology = false;
        std::string timeline;
        gpu::TimelineOptions tl;
        uint32_t warp = 0;
        uint32_t threads = 0;
        ConfigOptions cfg;
    };
    auto o = std::make_shared<Opts>();
    cmd->add_option("trace", o->trace, "apitrace .trace file or .gcs command stream")->required();
    cmd->add_option("-o,--out", o->out, "output folder (frames/, report.json, host.json)")
        ->required();
    cmd->add_option("--frames", o->frames,
                    "frames to write, e.g. 0,2,5-7, or none (default: all); with --sampling "
                    "frames, frames neither written nor read by a simulated one are not rendered");
    cmd->add_option(
        "--snapshot", o->snapshot,
        "after these calls write OUT/snapshots/NNNNNNNNNN.png (the call number), as "
        "glretrace --snapshot does: the framebuffer bound for drawing, or the frame a "
        "present shows; call numbers and ranges (361,391-421), frame, draw, readpixels");
    o->cfg.add(cmd);
    cmd->add_option(
        "--fidelity", o->fidelity,
        "functional, approximate (default), detailed or adaptive (same as --set sim.fidelity=...)");
    cmd->add_option("--sampling", o->sampling,
                    "none, frames or draws (same as --set sim.sampling=...)");
    cmd->add_option("--sample-frames", o->sample_frames,
                    "frame sampling: frames to simulate (same as --set sim.sample_frames=...)");
    cmd->add_option("--warp-width", o->warp, "lanes per warp (same as --set gpu.warp_width=...)");
    cmd->add_option("--timeline", o->timeline,
                    "write a Chrome/Perfetto trace-event JSON timeline: busy spans per block per "
                    "draw and per window, "
                    "queue occupancy, DRAM bandwidth per channel, warps resident per core, frame "
                    "and draw markers");
    cmd->add_option("--timeline-interval", o->tl.interval_cycles,
                    "timeline window in core cycles (default 1000; doubles as windows merge)")
        ->check(CLI::Range(uint64_t(1), uint64_t(1) << 40));
    cmd->add_option("--timeline-max-windows", o->tl.max_windows,
                    "most windows kept: past it neighbours merge in pairs (default 4096)")
        ->check(CLI::Range(size_t(2), size_t(1) << 24));
    cmd->add_option("--timeline-max-draws", o->tl.max_draws,
                    "past this many draws, the per-draw spans become per-frame (default 20000)");
    cmd->add_option("--timeline-max-batches", o->tl.max_batches,
                    "batch spans (vertex and primitive batches, fragment warps at the ROP, texture "
                    "instructions, packets, "
                    "copies) and warp lifetimes kept; 0 for none (default 100000)");
    cmd->add_flag("--topology", o->topology,
                  "print the blocks the GPU was built from and how they connect");
    cmd->add_flag("--allow-unsupported", o->allow_unsupported,
                  "skip calls the driver does not implement, counting them");
    cmd->add_flag("-q,--quiet", o->quiet, "no progress output and no summary table");
    cmd->add_option("--threads", o->threads,
                    "host threads for the functional work: a draw's vertex batches and fragment "
                    "warps, and at the timing levels fragment warps shaded ahead of the timing "
                    "model (default: the host's cores; results are the same at any count)")
        ->check(CLI::Range(1u, 1024u));
    return [o] {
        const auto t0 = std::chrono::steady_clock::now();
        SimulationOptions so;
        so.trace = o->trace;
        so.config = o->cfg.build();
        config::GpuConfig& gc = so.config;
        if (!o->fidelity.empty()) config::set(gc, "sim.fidelity=" + o->fidelity);
        if (o->warp) config::set(gc, "gpu.warp_width=" + std::to_string(o->warp));
        if (!o->sampling.empty()) config::set(gc, "sim.sampling=" + o->sampling);
        if (!o->sample_frames.empty()) config::set(gc, "sim.sample_frames=" + o->sample_frames);
        so.no_frames = o->frames == "none";
        if (!so.no_frames) so.frames = parse_frames(o->frames);
        so.allow_unsupported = o->allow_unsupported;
        so.threads = o->threads;
        if (!o->snapshot.empty()) so.snapshots = trace::CallSet(o->snapshot, "--snapshot");
        if (!o->timeline.empty()) so.timeline = o->tl;
        so.report = (fs::path(o->out) / "report.json").string();
        FrameWriter writer((o->threads ? o->threads : func::host_threads()) > 1);
        writer.dir = fs::path(o->out) / "frames";
        writer.wanted.insert(so.frames.begin(), so.frames.end());
        writer.none = so.no_frames;
        Progress progress(o->quiet);
        writer.progress = &progress;
        so.frame_sink = &writer;
        so.on_frame_count = [&writer](size_t n) {
            writer.total_frames = n;
            writer.t0 = std::chrono::steady_clock::now();
        };
        if (o->topology)
            so.on_built = [](const gpu::Gpu& g) { fmt::print("{}", g.topology().print()); };
        Simulation sim(std::move(so));
        fs::create_directories(writer.dir);
        if (!o->snapshot.empty()) {
            writer.snapshot_dir = fs::path(o->out) / "snapshots";
            fs::remove_all(writer.snapshot_dir);
            fs::create_directories(writer.snapshot_dir);
        }
        writer.gpu = &sim.functional();
        sim.run();
        writer.files.finish();
        if (!o->timeline.empty()) sim.write_timeline(o->timeline);
        progress.done();
        sim.write_report((fs::path(o->out) / "report.json").string());
        // The summary needs the frames' totals, not their draws (and a quiet
        // run no summary: building it again costs a tenth of a short run).
        const nlohmann::json report = o->quiet ? nlohmann::json() : sim.report(false);
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const func::FunctionalGpu& gpu = sim.functional();
        const auto& tot = gpu.totals();
        nlohmann::json host = {
            {"wall_seconds", secs},
            {"frames", gpu.frames().size()},
            {"seconds_per_frame", gpu.frames().empty() ? 0.0 : secs / double(gpu.frames().size())},
            {"fragments_shaded", tot.ps_invocations},
            {"fragments_per_second", double(tot.ps_invocations) / secs},
            {"threads", sim.params().functional.threads}};
        if (!o->snapshot.empty()) host["snapshots_written"] = writer.snapshots;
        if (const shader::DiskCache* sc = shader::disk_cache()) {
            const auto st = sc->stats();
            host["shader_cache"] = {{"dir", sc->dir().string()},
                                    {"hits", st.hits},
                                    {"misses", st.misses},
                                    {"writes", st.writes}};
        }
        if (sim.timing()) {
            if (const gpu::ShadeAhead* sa = sim.timing()->shade_ahead()) {
                const gpu::ShadeAhead::Counts c = sa->counts();
                // Vertex batches and fragment warps alike.
                host["warps_shaded_ahead"] = c.ahead;
                host["warps_shaded_when_needed"] = c.late;
                host["warps_waited_for"] = c.waited;
                // Fragment warps whose ROP work a helper thread ran.
                host["warps_rop_ahead"] = c.rop_ahead;
            }
            // The report's timing.core_cycles.
            const gpu::Interval& run = sim.timing()->total();
            const uint64_t cycles = sim.timing()->context().core.cycle_of(run.end - run.start);
            host["simulated_core_cycles"] = cycles;
            host["simulated_cycles_per_second"] = double(cycles) / secs;
        }
        write_json((fs::path(o->out) / "host.json").string(), host);
        if (!o->quiet) {
            fmt::print("{}: {} frames, {} draws in {:.2f} s; frames in {}\n", o->trace,
                       gpu.frames().size(), gpu.draws().size(), secs, writer.dir.string());
            fmt::print("{}", summary_table(report));
        }
        for (uint64_t call : sim.driver_stats().snapshots_missed)
            fmt::print(stderr, "warning: call {}: no framebuffer to snapshot\n", call);
        for (const auto& [name, u] : sim.driver_stats().unsupported)
            fmt::print(stderr, "warning: skipped {} unsupported {} calls (first at call {})\n",
                       u.count, name, u.first_call);
        return 0;
    };
}

Runner add_compare(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "compare",
        "PSNR and largest per-channel error of each frame (or snapshot) against references");
    struct Opts {
        std::string ref, out, softpipe, diff, json;
    };
    auto o = std::make_shared<Opts>();
    cmd->add_option("--json", o->json,
                    "also write each image's figures and its worst pixel to this file");
    cmd->add_option("ref", o->ref,
                    "reference frames (frame_NNNN.png) or snapshots (NNNNNNNNNN.png, as "
                    "apitrace replay --snapshot-prefix writes them)")
        ->required();
    cmd->add_option("out", o->out, "images to check: a gpusim run folder, its frames or snapshots")
        ->required();
    cmd->add_option("--softpipe", o->softpipe,
                    "softpipe's frames too: apply the Mesa envelope rule (ref is llvmpipe)");
    cmd->add_option("--diff", o->diff, "folder for the difference images (default: OUT/diff)");
    return [o] {
        const ImageList refs = list_images(o->ref);
        const ImageList outs = list_images(o->out, refs.kind);
        const bool snapshots = refs.kind == ImageKind::Snapshots;
        const auto name = [&](uint64_t i) {
            return snapshots ? snapshot_name(i) : frame_name(uint32_t(i));
        };
        std::map<uint64_t, std::string> soft;
        if (!o->softpipe.empty())
            for (auto& [i, p] : list_images(o->softpipe, refs.kind).images) soft[i] = p;
        fs::path diff_dir = o->diff.empty() ? fs::path(o->out) / "diff" : fs::path(o->diff);
        fs::create_directories(diff_dir);
        std::map<uint64_t, std::string> ours(outs.images.begin(), outs.images.end());
        int matched = 0, at40 = 0, compared = 0;
        nlohmann::json js = nlohmann::json::array();
        const int w = snapshots ? 10 : 5;
        fmt::print("{:>{}} {:>10} {:>9}{}\n", snapshots ? "call" : "frame", w, "PSNR dB", "max err",
                   soft.empty() ? "" : "  softpipe dB  mesa apart dB  verdict");
        for (const auto& [i, rp] : refs.images) {
            auto it = ours.find(i);
            if (it == ours.end()) {
                fmt::print("{:>{}} missing from {}\n", i, w, o->out);
                js.push_back({{snapshots ? "call" : "frame", i}, {"missing", true}});
                continue;
            }
            func::Image a = func::read_png(it->second), b = func::read_png(rp), dimg;
            FrameDiff d = diff(a, b, &dimg);
            func::write_png((diff_dir / name(i)).string(), dimg);
            ++compared;
            fmt::print("{:>{}} {:>10.2f} {:>9}", i, w, d.psnr, d.max_error);
            nlohmann::json ji = {
                {snapshots ? "call" : "frame", i},
                {"psnr", d.mse == 0 ? nlohmann::json(nullptr) : nlohmann::json(d.psnr)},
                {"max_error", d.max_error}};
            if (d.max_error)
                ji["worst"] = {{"x", d.worst_x},
                               {"y", d.worst_y},
                               {"ours", d.worst_a},
                               {"reference", d.worst_b}};
            js.push_back(ji);
            if (auto s = soft.find(i); s != soft.end()) {
                Verdict v = judge(a, b, func::read_png(s->second));
                matched += v.matches;
                at40 += v.at_40db;
                fmt::print("  {:>11.2f}  {:>13.2f}  {}", v.vs_softpipe, v.mesa_apart,
                           v.matches ? "match" : "MISMATCH");
            }
            fmt::print("\n");
        }
        if (!soft.empty())
            fmt::print("{} of {} frames match; {} at 40 dB or better\n", matched, compared, at40);
        if (!o->json.empty()) write_json(o->json, js);
        return 0;
    };
}

}  // namespace gpusim::app
