// The timeline (`gpusim run --timeline`): counters and gauges sampled per
// window while the GPU runs, written as Chrome / Perfetto trace-event JSON.

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "common/error.hpp"
#include "gpu/clip/primitive_assembly.hpp"
#include "gpu/common/timeline_windows.hpp"
#include "gpu/gpu.hpp"
#include "gpu/memory/memory_controller.hpp"
#include "gpu/raster/rasterizer.hpp"
#include "gpu/rop/rop.hpp"
#include "gpu/shader_core/shader_core.hpp"
#include "gpu/vertex_fetch/vertex_fetch.hpp"

namespace gpusim::gpu {

void Gpu::enable_timeline(const TimelineOptions& o) {
    tl_opts_ = std::make_unique<TimelineOptions>(o);
    ctx_.batches.on = o.max_batches > 0;
    ctx_.batches.max = o.max_batches;
    for (const auto& b : ctx_.blocks) {
        tl_counters_.push_back(b.busy);
        tl_counter_names_.push_back(b.name);
    }
    for (uint32_t c = 0; c < channels(); ++c) {
        tl_counters_.push_back(mc_->stats().channel[c].bytes);
        tl_counter_names_.push_back(fmt::format("dram.ch{}", c));
    }
    for (size_t i = 0; i < cores_.size(); ++i) {
        ShaderCore* core = cores_[i].get();
        tl_gauges_.push_back({"queue occupancy", fmt::format("core{}.in", i),
                              [core] { return double(core->in.num_available()); }});
    }
    tl_gauges_.push_back(
        {"queue occupancy", "vertex_fetch.in", [this] { return double(vf_->in.num_available()); }});
    tl_gauges_.push_back(
        {"queue occupancy", "clip.in", [this] { return double(pa_->in.num_available()); }});
    tl_gauges_.push_back(
        {"queue occupancy", "raster.in", [this] { return double(rs_->in.num_available()); }});
    tl_gauges_.push_back(
        {"queue occupancy", "rop.in", [this] { return double(rop_->in.num_available()); }});
    for (uint32_t c = 0; c < channels(); ++c)
        tl_gauges_.push_back({"DRAM queue (bursts)", fmt::format("dram.ch{}", c),
                              [this, c] { return double(mc_->queued(c)); }});
    for (size_t i = 0; i < cores_.size(); ++i) {
        ShaderCore* core = cores_[i].get();
        tl_gauges_.push_back({"warps resident", fmt::format("core{}", i),
                              [core] { return double(core->resident_warps()); }});
    }
}

void Gpu::timeline_sample() {
    const Snapshot s = ctx_.stats.snapshot();
    std::vector<uint64_t> v(tl_counters_.size());
    for (size_t i = 0; i < v.size(); ++i) v[i] = tl_counters_[i].in(s);
    std::vector<double> g(tl_gauges_.size());
    for (size_t i = 0; i < g.size(); ++i) g[i] = tl_gauges_[i].read();
    tl_->close(now_tick(), v, g);
    // The next window ends at the first observation at or after the next
    // multiple of the (possibly doubled) interval.
    time_observer.next = (now_tick() / tl_->interval() + 1) * tl_->interval();
}

void Gpu::write_timeline(const std::string& path) const {
    using nlohmann::json;
    if (!tl_) fail("no timeline was recorded");
    const double us_per_tick = 1e-9;  // ticks are femtoseconds
    const auto us = [&](Tick t) { return double(t) * us_per_tick; };
    std::ofstream out(path);
    if (!out) fail("{}: cannot write the timeline", path);
    // Streamed one event per line: a long run's file is written without
    // holding all of it in memory.
    out << "{\"displayTimeUnit\":\"ns\",\n\"otherData\":"
        << json({{"generator", "gpusim run --timeline"},
                 {"interval_core_cycles", ctx_.core.cycle_of(tl_->interval())},
                 {"windows", tl_->windows().size()},
                 {"draws", draws().size()},
                 {"batch_spans", ctx_.batches.spans.size()},
                 {"batch_spans_truncated", ctx_.batches.truncated},
                 {"frames", frames().size()}})
               .dump()
        << ",\n\"traceEvents\":[\n";
    bool first = true;
    auto ev = [&](const json& e) {
        out << (first ? "" : ",\n") << e.dump();
        first = false;
    };
    enum { kDraws = 1, kWindows = 2, kCounters = 3, kBatches = 4 };
    ev({{"name", "process_name"},
        {"ph", "M"},
        {"pid", kDraws},
        {"args", {{"name", "busy per draw"}}}});
    ev({{"name", "process_name"},
        {"ph", "M"},
        {"pid", kWindows},
        {"args", {{"name", "busy per window"}}}});
    ev({{"name", "process_name"},
        {"ph", "M"},
        {"pid", kCounters},
        {"args", {{"name", "counters"}}}});
    if (ctx_.batches.on)
        ev({{"name", "process_name"},
            {"ph", "M"},
            {"pid", kBatches},
            {"args", {{"name", "busy per batch, warps"}}}});
    const size_t nb = ctx_.blocks.size();
    ev({{"name", "thread_name"},
        {"ph", "M"},
        {"pid", kDraws},
        {"tid", 0},
        {"args", {{"name", "draws and frames"}}}});
    for (size_t b = 0; b < nb; ++b)
        for (int pid : {int(kDraws), int(kWindows), int(kBatches)})
            if (pid != kBatches || ctx_.batches.on)
                ev({{"name", "thread_name"},
                    {"ph", "M"},
                    {"pid", pid},
                    {"tid", b + 1},
                    {"args", {{"name", ctx_.blocks[b].name}}}});
    // A block's busy cycles over a stretch, as a span from the stretch's
    // start: the cycles are in args, the span as long as they take (at most
    // the stretch).
    auto busy_span = [&](int pid, size_t b, const std::string& name, Tick start, Tick end,
                         uint64_t cycles) {
        if (!cycles) return;
        const Tick len = std::min<Tick>(end - start, cycles * ctx_.blocks[b].clock->period);
        ev({{"name", name},
            {"ph", "X"},
            {"pid", pid},
            {"tid", b + 1},
            {"ts", us(start)},
            {"dur", us(len)},
            {"args", {{"busy_cycles", cycles}, {"clock", ctx_.blocks[b].clock->name}}}});
    };
    // Per draw (or per frame past max_draws), with the stretches between draws
    // (uploads, clears, copies, command fetch) as their own spans, so that
    // each track adds up to the run.
    std::vector<size_t> busy_idx(nb);
    for (size_t b = 0; b < nb; ++b) busy_idx[b] = ctx_.blocks[b].busy.index();
    struct Stretch {
        std::string name;
        Tick start, end;
        const std::vector<uint64_t>*before, *after;
    };
    std::vector<Stretch> stretches;
    const bool per_frame = draws().size() > tl_opts_->max_draws;
    const size_t units = per_frame ? frames().size() : draws().size();
    const std::vector<uint64_t>* prev = &total_.before;
    Tick prev_end = total_.start;
    for (size_t i = 0; i < units; ++i) {
        const Interval& d = per_frame ? frames()[i] : draws()[i];
        if (d.after.empty()) continue;
        stretches.push_back({"between draws", prev_end, d.start, prev, &d.before});
        const std::string name = per_frame
                                     ? fmt::format("frame {}", i)
                                     : fmt::format("draw {} (call {}, program {})", i,
                                                   f_.draws()[i].call_no, f_.draws()[i].program);
        stretches.push_back({name, d.start, d.end, &d.before, &d.after});
        if (!per_frame)
            ev({{"name", name},
                {"ph", "X"},
                {"pid", kDraws},
                {"tid", 0},
                {"ts", us(d.start)},
                {"dur", us(d.end - d.start)},
                {"args",
                 {{"level", level_name(d.level)},
                  {"core_cycles", ctx_.core.cycle_of(d.end - d.start)}}}});
        prev = &d.after;
        prev_end = d.end;
    }
    stretches.push_back({"between draws", prev_end, total_.end, prev, &total_.after});
    for (const auto& s : stretches)
        for (size_t b = 0; b < nb; ++b)
            busy_span(kDraws, b, s.name, s.start, std::max(s.start, s.end),
                      (*s.after)[busy_idx[b]] - (*s.before)[busy_idx[b]]);
    for (size_t i = 0; i < frames().size(); ++i)
        if (!frames()[i].after.empty())
            ev({{"name", fmt::format("frame {} presented", i)},
                {"ph", "i"},
                {"s", "g"},
                {"pid", kDraws},
                {"tid", 0},
                {"ts", us(frames()[i].end)}});
    // Per window: busy spans, DRAM bandwidth per channel, gauges.
    for (const auto& w : tl_->windows()) {
        for (size_t b = 0; b < nb; ++b) busy_span(kWindows, b, "busy", w.start, w.end, w.delta[b]);
        const double ns = double(w.end - w.start) * 1e-6;
        json bw = json::object();
        for (size_t k = nb; k < w.delta.size(); ++k)
            bw[tl_counter_names_[k]] = ns > 0 ? double(w.delta[k]) / ns : 0.0;  // bytes/ns = GB/s
        ev({{"name", "DRAM GB/s"},
            {"ph", "C"},
            {"pid", kCounters},
            {"ts", us(w.start)},
            {"args", bw}});
        std::map<std::string, json> tracks;
        for (size_t g = 0; g < tl_gauges_.size(); ++g)
            tracks[tl_gauges_[g].track][tl_gauges_[g].name] = w.gauge[g];
        for (auto& [track, args] : tracks)
            ev({{"name", track},
                {"ph", "C"},
                {"pid", kCounters},
                {"ts", us(w.start)},
                {"args", args}});
    }
    // Per batch: the busy cycles each piece of work charged, and each warp's
    // life on its core, from admission to retirement (async: they overlap).
    std::unordered_map<const Block*, size_t> tid;
    for (size_t b = 0; b < nb; ++b) tid[&ctx_.blocks[b]] = b + 1;
    for (const auto& s : ctx_.batches.spans) {
        const size_t t = tid.at(s.block);
        if (s.cycles) {
            ev({{"name", "busy"},
                {"ph", "X"},
                {"pid", kBatches},
                {"tid", t},
                {"ts", us(s.start)},
                {"dur", us(s.end - s.start)},
                {"args", {{"busy_cycles", s.cycles}}}});
        } else {
            const std::string id = fmt::format("0x{:x}", (uint64_t(t) << 48) | s.id);
            const char* kind = s.id & 1 ? "fragment warp" : "vertex warp";
            ev({{"name", kind},
                {"cat", "warp"},
                {"ph", "b"},
                {"id", id},
                {"pid", kBatches},
                {"tid", t},
                {"ts", us(s.start)}});
            ev({{"name", kind},
                {"cat", "warp"},
                {"ph", "e"},
                {"id", id},
                {"pid", kBatches},
                {"tid", t},
                {"ts", us(s.end)}});
        }
    }
    out << "\n]}\n";
}

}  // namespace gpusim::gpu
