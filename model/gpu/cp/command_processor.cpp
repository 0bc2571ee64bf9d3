#include "gpu/cp/command_processor.hpp"

#include <fmt/format.h>

#include <bit>

#include "common/error.hpp"

namespace gpusim::gpu {

using sc_core::wait;

namespace {
constexpr uint64_t kThreadStack = 64ull << 20;  // the functional GPU recurses deeply

// Sample slots of a surface (its pixels when single-sampled).
uint64_t slots(const gcs::SurfaceDesc& s) {
    const gcs::SurfaceLayout l = s.layout();
    return uint64_t(l.width) * l.height;
}
}  // namespace

CommandProcessor::CommandProcessor(sc_core::sc_module_name n, Context& ctx,
                                   const CommandProcessorParams& p, const CopyEngineParams& copy,
                                   uint32_t cores, func::FunctionalGpu& f, DrawPolicy& policy)
    : sc_module(n),
      in("in"),
      to_vertex_fetch("to_vertex_fetch"),
      to_clip("to_clip"),
      to_tessellator("to_tessellator"),
      to_geometry("to_geometry"),
      memory("memory"),
      rop_caches("rop_caches"),
      dram("dram"),
      ctx_(ctx),
      f_(f),
      policy_(policy),
      packet_cycles_(p.packet_cycles),
      draw_cycles_(p.draw_cycles),
      prefetch_(p.prefetch_lines),
      shift_(uint32_t(std::countr_zero(p.line_bytes))),
      cores_(cores),
      st_{Counter(), ctx.block<CpStall>(basename(), ctx.core, "decoding packets")},
      copy_(ctx, copy, memory) {
    st_.packets = ctx.stats.add(std::string(basename()) + ".packets", "packets", "packets decoded");
    SC_HAS_PROCESS(CommandProcessor);
    SC_THREAD(run);
    set_stack_size(kThreadStack);
}

void CommandProcessor::mem_response(uint64_t line, Tick) {
    arrived_[line] = 1;
    fetch_ev_.notify(sc_core::SC_ZERO_TIME);
}

bool CommandProcessor::draw_complete() const {
    return rasterized_ && warps_retired_ == warps_made_ && batches_shaded_ == batches_;
}

void CommandProcessor::write(const DrawProgress& p) {
    switch (p.kind) {
        case DrawProgress::VertexBatchShaded:
            ++batches_shaded_;
            break;
        case DrawProgress::ControlWarpShaded:
        case DrawProgress::EvaluationBatchShaded:
            break;
        case DrawProgress::Rasterized:
            rasterized_ = true;
            warps_made_ = p.index;
            break;
        case DrawProgress::FragmentWarpRetired:
            ++warps_retired_;
            break;
        default:
            return;
    }
    if (draw_complete()) draw_done_.notify(sc_core::SC_ZERO_TIME);
}

// Waits until the command buffer's bytes [0, end) have arrived, keeping
// `prefetch_` lines in flight ahead.
void CommandProcessor::fetch_to(const Submission& s, uint64_t end) {
    const uint64_t first = s.address >> shift_;
    const uint64_t last_needed = ((s.address + end - 1) >> shift_) - first;
    const uint64_t total = ((s.address + s.bytes - 1) >> shift_) - first + 1;
    const uint64_t want = std::min(total, last_needed + 1 + prefetch_);
    const Tick t = ctx_.core.edge_at_or_after(now_tick());
    while (requested_ < want) {
        const Tick ready = memory->request(
            {first + requested_, false, false, Client::Command, 0xff, this, requested_}, t);
        if (ready != kNeverTick) ctx_.events->at(ready, this, requested_);
        ++requested_;
    }
    const Tick t0 = now_tick();
    while (consumed_ <= last_needed) {
        if (arrived_[consumed_]) {
            ++consumed_;
            continue;
        }
        wait(fetch_ev_);
    }
    st_.time.stall(CpStall::Fetch) += ctx_.core.cycle_of(now_tick() - t0);
}

void CommandProcessor::charge(uint64_t cycles) {
    ctx_.busy(st_.time, now_tick(), cycles);
    if (cycles) wait(to_time(cycles * ctx_.core.period));
}

void CommandProcessor::clean_rop_caches() {
    for (int i = 0; i < rop_caches.size(); ++i) rop_caches[i]->clean(now_tick());
}

void CommandProcessor::draw(const gcs::DrawPkt& pkt) {
    func::FunctionalGpu& f = f_;
    const DrawInfo info{draw_key(pkt, f.registers(), f.render_targets()), draws_.size()};
    const DrawChoice choice = policy_.choose(info);
    if (choice.estimate) {
        // Run functionally; its figures are its representative's, scaled by the work.
        f.packet(gcs::Packet(pkt));
        Interval iv = policy_.estimate(info, f.draws().back());
        add_extra(iv);
        draws_.push_back(std::move(iv));
        return;
    }
    dram->select(choice.model);
    charge(draw_cycles_);
    Interval iv;
    iv.start = now_tick();
    iv.before = ctx_.stats.snapshot();
    iv.level = choice.model == DramModel::Detailed ? Level::Detailed : Level::Approximate;
    func::DrawRun run(f, pkt);
    DrawState d;
    d.run = &run;
    d.index = draws_.size();
    d.tessellated = run.tessellated();
    d.geometry = run.has_geometry();
    draw_ = int64_t(d.index);
    batches_ = run.vertex_batches().size();
    batches_shaded_ = 0;
    warps_retired_ = warps_made_ = 0;
    rasterized_ = false;
    // Each core's constant cache loads the uniform block.
    const auto& regs = f.registers();
    const uint64_t ua =
        uint64_t(regs[gcs::REG_UNIFORM_ADDR_LO]) | uint64_t(regs[gcs::REG_UNIFORM_ADDR_HI]) << 32;
    const uint64_t ub = regs[gcs::REG_UNIFORM_SIZE];
    if (ub)
        for (uint32_t c = 0; c < cores_; ++c)
            for (uint64_t l = ua >> shift_; l <= (ua + ub - 1) >> shift_; ++l)
                memory->request({l, false, false, Client::Uniform}, now_tick());
    if (d.tessellated) {
        if (to_tessellator.size() == 0)
            fail(
                "draw at call {}: patches, but the trace's first pass found none and built no "
                "tessellator",
                pkt.call_no);
        to_tessellator->write({&d});
    }
    if (d.geometry) {
        if (to_geometry.size() == 0)
            fail(
                "draw at call {}: a geometry shader, but the trace's first pass found none and "
                "built no geometry front end",
                pkt.call_no);
        to_geometry->write({&d});
    }
    to_vertex_fetch->write({&d});
    to_clip->write({&d});
    const Tick t0 = now_tick();
    while (!draw_complete()) wait(draw_done_);
    st_.time.stall(CpStall::Draw) += ctx_.core.cycle_of(now_tick() - t0);
    run.finish();
    iv.end = now_tick();
    iv.after = ctx_.stats.snapshot();
    (choice.model == DramModel::Detailed ? frame_detailed_ : frame_approximate_) = true;
    policy_.observe(info, f.draws().back(), iv, choice.model);
    draws_.push_back(std::move(iv));
    dram->select(policy_.between_draws());
}

void CommandProcessor::add_extra(const Interval& iv) {
    if (extra_.empty()) extra_.assign(iv.after.size(), 0);
    for (size_t i = 0; i < iv.after.size(); ++i) extra_[i] += iv.after[i] - iv.before[i];
    extra_span_ += iv.end - iv.start;
}

// Ends the frame being measured at a present.
void CommandProcessor::end_frame() {
    frame_.end = now_tick();
    frame_.after = ctx_.stats.snapshot();
    frame_.level = frame_detailed_ && frame_approximate_ ? Level::Mixed
                   : frame_approximate_                  ? Level::Approximate
                                                         : Level::Detailed;
    Interval f = extra_.empty() ? frame_ : combine(frame_, extra_, extra_span_);
    f.level = frame_.level;
    if (policy_.frame(frame_no_) == DrawPolicy::FrameRole::Warmup) {
        // It ran only to warm the caches and DRAM rows for the
        // representative after it; its figures are its own
        // representative's, like any other member's.
        f.level = Level::Estimated;
        f.from = policy_.representative(frame_no_);
    }
    frames_.push_back(std::move(f));
    extra_.clear();
    extra_span_ = 0;
    frame_detailed_ = frame_approximate_ = false;
    frame_ = Interval{now_tick(), 0, ctx_.stats.snapshot(), {}};
}

// A packet of a frame that frame sampling leaves out: it runs functionally.
void CommandProcessor::skip(gcs::Packet&& p, int64_t rep) {
    const bool present = std::holds_alternative<gcs::PresentPkt>(p);
    const bool is_draw = std::holds_alternative<gcs::DrawPkt>(p);
    f_.packet(std::move(p));
    if (is_draw) {
        Interval iv;
        iv.level = Level::Estimated;
        draws_.push_back(std::move(iv));
    }
    if (present) {
        Interval iv;
        iv.level = Level::Estimated;
        iv.from = rep;
        frames_.push_back(std::move(iv));
        ++frame_no_;
        frame_ = Interval{now_tick(), 0, ctx_.stats.snapshot(), {}};
    }
}

void CommandProcessor::execute(const gcs::Packet& p) {
    func::FunctionalGpu& f = f_;
    std::vector<uint64_t> rd, wr;
    std::visit(
        [&](const auto& x) {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, gcs::DrawPkt>) {
                draw(x);
            } else if constexpr (std::is_same_v<T, gcs::WriteMemPkt>) {
                f.execute(p);
                if (!x.data.empty())
                    for (uint64_t l = x.address >> shift_;
                         l <= (x.address + x.data.size() - 1) >> shift_; ++l)
                        wr.push_back(l);
                st_.time.stall(CpStall::Copy) += copy_.copy(rd, Client::Command, wr, x.client);
            } else if constexpr (std::is_same_v<T, gcs::WriteSurfacePkt>) {
                f.execute(p);
                rect_lines(x.dst, int32_t(x.x), int32_t(x.y), x.w, x.h, shift_, wr);
                st_.time.stall(CpStall::Copy) += copy_.copy(rd, Client::Command, wr, x.client);
            } else if constexpr (std::is_same_v<T, gcs::ClearPkt>) {
                f.execute(p);
                const auto& t = f.render_targets();
                std::vector<std::pair<uint64_t, Client>> lines;
                uint64_t pixels = 0;
                if (x.mask & 0x4000) {
                    surface_lines(t.color, shift_, wr);
                    pixels = slots(t.color);
                    // Every colour target is cleared (MRT: targets 1-3 too).
                    for (const auto& m : f.more_color_targets().color) {
                        surface_lines(m, shift_, wr);
                        if (m.valid()) pixels += slots(m);
                    }
                    for (uint64_t l : wr) lines.emplace_back(l, Client::Color);
                }
                if (x.mask & (0x100 | 0x400)) {
                    std::vector<uint64_t> dl;
                    surface_lines(t.depth, shift_, dl);
                    if (t.stencil.address != t.depth.address) surface_lines(t.stencil, shift_, dl);
                    for (uint64_t l : dl) lines.emplace_back(l, Client::Depth);
                    pixels = std::max(pixels, slots(t.depth));
                }
                st_.time.stall(CpStall::Copy) += copy_.clear(lines, pixels);
            } else if constexpr (std::is_same_v<T, gcs::GenerateMipmapPkt>) {
                clean_rop_caches();
                f.execute(p);
                for (uint32_t face = 0; face < x.desc.faces; ++face)
                    for (uint32_t l = 0; l + 1 < x.desc.levels; ++l) {
                        surface_lines(x.desc.level_surface(l, face), shift_, rd);
                        surface_lines(x.desc.level_surface(l + 1, face), shift_, wr);
                    }
                st_.time.stall(CpStall::Copy) +=
                    copy_.copy(rd, Client::Texture, wr, Client::Texture);
            } else if constexpr (std::is_same_v<T, gcs::CopySurfacePkt>) {
                clean_rop_caches();
                f.execute(p);
                // The source rectangle's sample slots (a resolve reads every sample).
                const gcs::SampleGrid g = x.src.grid();
                rect_lines(x.src, x.src_x * int32_t(g.x), x.src_y * int32_t(g.y),
                           x.source_w() * g.x, x.source_h() * g.y, shift_, rd);
                rect_lines(x.dst, x.dst_x, x.dst_y, x.w, x.h, shift_, wr);
                st_.time.stall(CpStall::Copy) +=
                    copy_.copy(rd, x.aspects ? Client::Depth : Client::Color, wr, x.client);
            } else if constexpr (std::is_same_v<T, gcs::PresentPkt>) {
                clean_rop_caches();
                f.execute(p);
                end_frame();
                ++frame_no_;
            } else {
                f.execute(p);
            }
        },
        p);
}

void CommandProcessor::run() {
    ctx_.guard([&] {
        total_.before = ctx_.stats.snapshot();
        frame_ = Interval{0, 0, ctx_.stats.snapshot(), {}};
        for (;;) {
            const Submission s = in.read();
            if (s.end) break;
            arrived_.assign(
                s.bytes ? ((s.address + s.bytes - 1) >> shift_) - (s.address >> shift_) + 1 : 0, 0);
            requested_ = consumed_ = 0;
            uint64_t off = 0;
            size_t snap = 0;
            // Snapshots up to `at`, taken for free once what precedes them has run.
            auto snapshots_to = [&](uint64_t at) {
                for (; snap < s.snapshots.size() && s.snapshots[snap].first <= at; ++snap)
                    f_.execute(s.snapshots[snap].second);
            };
            while (off < s.bytes) {
                snapshots_to(off);
                size_t used = 0;
                gcs::Packet p =
                    gcs::decode(f_.memory().at(s.address + off, s.bytes - off), s.bytes - off, used,
                                fmt::format("command buffer at 0x{:x}", s.address));
                if (policy_.frame(frame_no_) == DrawPolicy::FrameRole::Skipped) {
                    off += used;
                    skip(std::move(p), policy_.representative(frame_no_));
                    continue;
                }
                fetch_to(s, off + used);
                off += used;
                ++st_.packets;
                charge(packet_cycles_);
                execute(p);
            }
            snapshots_to(s.bytes);
        }
        // Everything the GPU still holds goes out, then the run ends.
        clean_rop_caches();
        total_.end = now_tick();
        total_.after = ctx_.stats.snapshot();
        finished_ = true;
        sc_core::sc_stop();
    });
}

}  // namespace gpusim::gpu
