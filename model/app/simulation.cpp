#include "app/simulation.hpp"

#include <algorithm>
#include <deque>

#include "app/report.hpp"
#include "common/error.hpp"
#include "gcs/stream.hpp"
#include "gpu/policy/frame_dependencies.hpp"
#include "gpu/policy/frame_sampling.hpp"

namespace gpusim::app {

namespace {

struct StopAfter {};

// Stops the command stream after the present of frame `last`.
struct FrameLimiter final : gcs::PacketSink {
    gcs::PacketSink& next;
    uint32_t last;
    uint32_t presented = 0;
    FrameLimiter(gcs::PacketSink& n, uint32_t l) : next(n), last(l) {}
    void packet(gcs::Packet&& p) override {
        const bool present = std::holds_alternative<gcs::PresentPkt>(p);
        next.packet(std::move(p));
        if (present && presented++ == last) throw StopAfter{};
    }
};

// The pass before a timed run: measures the frames and what the trace uses,
// and keeps the packets so the timed run does not translate the trace again,
// up to a memory bound past which it drops them and the driver runs twice.
struct Recorder final : gcs::PacketSink {
    static constexpr uint64_t kMaxBytes = uint64_t(256) << 20;
    gpu::FrameFeatures features;
    std::unique_ptr<gpu::FrameDependencies> deps;  // for frame sampling
    // A deque: packets are large (a TextureDesc's addresses), and a vector's
    // growth moved them all again (a fifth of a sampled run's time).
    std::deque<gcs::Packet> packets;
    uint64_t bytes = 0;
    bool overflowed = false;
    void packet(gcs::Packet&& p) override {
        features.observe(p);
        if (deps) deps->observe(p);
        if (overflowed) return;
        std::visit(
            [&](const auto& x) {
                using T = std::decay_t<decltype(x)>;
                bytes += sizeof(gcs::Packet);
                if constexpr (std::is_same_v<T, gcs::WriteMemPkt> ||
                              std::is_same_v<T, gcs::WriteSurfacePkt>)
                    bytes += x.data.size();
                if constexpr (std::is_same_v<T, gcs::ProgramPkt>)
                    for (const auto& s : x.shaders) bytes += s.source.size();
            },
            p);
        if (bytes > kMaxBytes) {
            overflowed = true;
            packets.clear();
            packets.shrink_to_fit();
            return;
        }
        packets.push_back(std::move(p));
    }
};

}  // namespace

Simulation::Simulation(SimulationOptions o) : o_(std::move(o)) {
    const config::GpuConfig& gc = o_.config;
    params_ = config::build(gc);
    const bool timed = params_.fidelity != config::Fidelity::Functional;
    if (o_.timeline && !timed)
        fail(
            "--timeline needs a timing fidelity (approximate, detailed or adaptive), not "
            "functional");
    if (o_.timeline && params_.sampling != config::Sampling::None)
        fail("--timeline needs a run without --sampling");
    if (!timed && params_.sampling != config::Sampling::None)
        fail(
            "--sampling {} needs a timing fidelity (approximate, detailed or adaptive), not "
            "functional",
            config::choice_name(params_.sampling));
    if (!o_.snapshots.empty() && gcs::is_command_stream(o_.trace))
        fail("{}: --snapshot takes the calls of an apitrace trace, and a command stream has none",
             o_.trace);
    params_.functional.threads = o_.threads ? o_.threads : func::host_threads();
    functional_ = std::make_unique<func::FunctionalGpu>(params_.functional, o_.frame_sink);
}

void Simulation::stream_frames() {
    const ReportStream::Written w = stream_->write_ready(*functional_, timing_.get());
    functional_->release_draws_before(w.draws);
    if (timing_) {
        timing_->release_draws_before(w.draws);
        const auto& q = functional_->queries();
        for (size_t i = q.released(); i < w.queries; ++i) timing_->forget_query(q[i].number);
    }
    functional_->release_queries_before(w.queries);
}

Simulation::~Simulation() = default;

void Simulation::run() {
    if (!o_.report.empty() && !o_.timeline)
        stream_ =
            std::make_unique<ReportStream>(o_.report, o_.frames, params_.functional.threads > 1);
    const uint32_t last = o_.frames.empty() || o_.no_frames
                              ? UINT32_MAX
                              : *std::max_element(o_.frames.begin(), o_.frames.end());
    std::function<void(gcs::PacketSink&)> produce = [&](gcs::PacketSink& sink) {
        FrameLimiter limit(sink, last);
        try {
            if (gcs::is_command_stream(o_.trace)) {
                gcs::StreamReader r(o_.trace);
                gcs::Packet p;
                while (r.next(p)) limit.packet(std::move(p));
            } else {
                driver::DriverOptions dopts;
                dopts.allow_unsupported = o_.allow_unsupported;
                dopts.snapshots = o_.snapshots;
                driver_stats_ = driver::replay_trace(o_.trace, limit, dopts);
            }
        } catch (const StopAfter&) {
        }
    };
    if (params_.fidelity == config::Fidelity::Functional) {
        if (stream_) functional_->on_frame = [this](uint32_t) { stream_frames(); };
        produce(*functional_);
        return;
    }
    // A pass through the driver alone measures every frame (for frame
    // sampling) and finds the blocks the trace needs.
    auto rec = std::make_shared<Recorder>();
    if (params_.sampling == config::Sampling::Frames)
        rec->deps = std::make_unique<gpu::FrameDependencies>();
    produce(*rec);
    const gpu::FrameFeatures& features = rec->features;
    gpu::TraceUsage usage;
    usage.textures = features.samples_textures();
    usage.tessellation = features.draws_patches();
    usage.geometry = features.uses_geometry();
    usage.texture_formats = features.texture_formats();
    if (o_.on_frame_count) o_.on_frame_count(features.frames().size());
    if (!rec->overflowed)
        produce = [rec](gcs::PacketSink& sink) {
            // Each packet let go once sent.
            while (!rec->packets.empty()) {
                sink.packet(std::move(rec->packets.front()));
                rec->packets.pop_front();
            }
        };
    gpu::SamplingPlan plan;
    if (params_.sampling == config::Sampling::Frames) {
        const size_t n = features.frames().size();
        // One frame in twenty by default, and never fewer than two: a
        // capture's first frame (its uploads) is rarely like the rest.
        const size_t k = params_.sample_frames
                             ? size_t(params_.sample_frames)
                             : std::max<size_t>(std::min<size_t>(n, 2), (n + 19) / 20);
        clusters_ = gpu::cluster_frames(features.frames(), k);
        plan.frame_representative = clusters_.representative;
        plan_rendering(*rec->deps);
    }
    timing_ = std::make_unique<gpu::Gpu>(params_, *functional_, usage, plan);
    if (o_.on_built) o_.on_built(*timing_);
    if (o_.timeline) timing_->enable_timeline(*o_.timeline);
    if (stream_) timing_->on_frame([this](uint32_t) { stream_frames(); });
    timing_->run(produce);
}

// Timing-only sampling: the frames frame sampling only takes figures for
// need no pixel work unless an image of theirs is wanted or a frame that
// renders reads what they draw (FrameDependencies).
void Simulation::plan_rendering(const gpu::FrameDependencies& deps) {
    const auto& rep = clusters_.representative;
    // Representatives, and the frames before them, timed to warm them up.
    std::vector<bool> must(rep.size(), false);
    for (size_t f = 0; f < rep.size(); ++f)
        must[f] = gpu::FrameSampling::role(rep, uint32_t(f)) != gpu::DrawPolicy::FrameRole::Skipped;
    const std::vector<bool> render = deps.render_plan(must, [&](uint32_t f) {
        if (o_.no_frames) return false;
        return o_.frames.empty() ||
               std::find(o_.frames.begin(), o_.frames.end(), f) != o_.frames.end();
    });
    unrendered_.clear();
    for (size_t f = 0; f < render.size(); ++f)
        if (!render[f]) unrendered_.push_back(uint32_t(f));
    if (!unrendered_.empty()) functional_->set_render_plan(render);
}

RunInfo Simulation::run_info() const {
    RunInfo info;
    info.trace = o_.trace;
    info.fidelity = params_.fidelity;
    info.config = config::values(o_.config);
    info.sampling = params_.sampling;
    info.clusters = clusters_;
    info.unrendered = unrendered_;
    return info;
}

nlohmann::json Simulation::report(bool with_draws) const {
    return make_report(run_info(), *functional_, o_.frames, timing_.get(), with_draws);
}

void Simulation::write_report(const std::string& path) const {
    if (!stream_)
        return app::write_report(path, run_info(), *functional_, o_.frames, timing_.get());
    if (path != o_.report)
        fail("{}: the report is being written to {} as the run goes", path, o_.report);
    stream_->finish(run_info(), *functional_, timing_.get());
}

void Simulation::write_timeline(const std::string& path) const {
    if (!timing_) fail("no timeline was recorded");
    timing_->write_timeline(path);
}

}  // namespace gpusim::app
