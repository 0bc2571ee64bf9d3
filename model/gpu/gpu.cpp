#include "gpu/gpu.hpp"

#include <fmt/format.h>

#include <bit>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "common/error.hpp"
#include "func/surface_ops.hpp"
#include "gpu/sampling.hpp"
#include "gpu/timeline.hpp"

namespace gpusim::gpu {

using sc_core::wait;

namespace {

constexpr uint64_t kRingSlots = 4;
constexpr uint64_t kSlotBytes = 64ull << 20;    // a command buffer's space in GPU memory
constexpr uint64_t kSubmitBytes = 1ull << 20;   // the host submits when a buffer has this much
constexpr uint64_t kThreadStack = 64ull << 20;  // the driver and the shader compiler recurse deeply

// The lines of the tiles that cover a rectangle of a surface.
void rect_lines(const gcs::SurfaceDesc& s, int32_t x, int32_t y, uint32_t w, uint32_t h,
                uint32_t shift, std::vector<uint64_t>& out) {
    if (!s.valid() || !w || !h) return;
    const gcs::SurfaceLayout l = s.layout();
    const uint32_t x0 = uint32_t(std::max(0, x)) >> l.shift_x,
                   y0 = uint32_t(std::max(0, y)) >> l.shift_y;
    const uint32_t x1 = std::min(l.tiles_x - 1, (uint32_t(std::max(0, x)) + w - 1) >> l.shift_x);
    const uint32_t y1 = std::min(l.tiles_y - 1, (uint32_t(std::max(0, y)) + h - 1) >> l.shift_y);
    for (uint32_t ty = y0; ty <= y1; ++ty)
        for (uint32_t tx = x0; tx <= x1; ++tx) {
            const uint64_t a = s.address + (uint64_t(ty) * l.tiles_x + tx) * l.tile_bytes;
            for (uint64_t line = a >> shift; line <= (a + l.tile_bytes - 1) >> shift; ++line)
                out.push_back(line);
        }
}

void surface_lines(const gcs::SurfaceDesc& s, uint32_t shift, std::vector<uint64_t>& out) {
    if (s.valid()) rect_lines(s, 0, 0, s.layout().width, s.layout().height, shift, out);
}

// Sample slots of a surface (its pixels when single-sampled).
uint64_t slots(const gcs::SurfaceDesc& s) {
    const gcs::SurfaceLayout l = s.layout();
    return uint64_t(l.width) * l.height;
}

// A stretch made of `a` and then `b`'s statistics and length (for figures
// that were extrapolated rather than simulated).
Interval combine(const Interval& a, const std::vector<uint64_t>& extra, Tick extra_span) {
    Interval out;
    out.level = a.level;
    out.start = 0;
    out.end = (a.end - a.start) + extra_span;
    out.before.assign(a.after.size(), 0);
    out.after.resize(a.after.size());
    for (size_t i = 0; i < a.after.size(); ++i)
        out.after[i] = a.after[i] - a.before[i] + (i < extra.size() ? extra[i] : 0);
    return out;
}

Interval scaled(const Interval& rep, double k) {
    Interval out;
    out.start = 0;
    out.end = Tick(double(rep.end - rep.start) * k + 0.5);
    out.before.assign(rep.after.size(), 0);
    out.after.resize(rep.after.size());
    for (size_t i = 0; i < rep.after.size(); ++i)
        out.after[i] = uint64_t(double(rep.after[i] - rep.before[i]) * k + 0.5);
    out.scale = k;
    return out;
}

// Draws alike enough to share a timing: program, mode, count, instances,
// index size and render targets.
uint64_t draw_key(const gcs::DrawPkt& d, const gcs::RegisterFile& regs,
                  const gcs::RenderTargetsPkt& t) {
    uint64_t h = 1469598103934665603ull;
    auto mix = [&](uint64_t v) {
        h ^= v;
        h *= 1099511628211ull;
    };
    mix(regs[gcs::REG_PROGRAM]);
    mix(d.mode);
    mix(d.count);
    mix(d.instances);
    mix(d.index_size);
    mix(t.color.address);
    mix(t.depth.address);
    return h;
}

}  // namespace

// --- Host --------------------------------------------------------------------------

// The host side: the driver replays the trace and its packets are written
// into command buffers in GPU memory, which are handed to the command
// processor (waiting when it is that far behind).
class Host : public sc_core::sc_module, public gcs::PacketSink {
  public:
    Host(sc_core::sc_module_name n, Context& ctx, func::GpuMemory& mem)
        : sc_module(n), out("submissions", int(kRingSlots - 2)), ctx_(ctx), mem_(mem) {
        SC_HAS_PROCESS(Host);
        SC_THREAD(run);
        set_stack_size(kThreadStack);
    }
    sc_core::sc_fifo<Submission> out;
    std::function<void(gcs::PacketSink&)> produce;

    void packet(gcs::Packet&& p) override {
        const size_t before = buf_.size();
        gcs::encode_into(p, buf_);
        if (buf_.size() > kSlotBytes)
            fail("a packet of {} bytes does not fit a {}-MiB command buffer", buf_.size() - before,
                 kSlotBytes >> 20);
        if (std::holds_alternative<gcs::PresentPkt>(p) || buf_.size() >= kSubmitBytes) submit();
    }

  private:
    void submit() {
        if (buf_.empty()) return;
        const uint64_t addr = func::GpuMemory::kCommandBase + (slot_++ % kRingSlots) * kSlotBytes;
        mem_.write(addr, buf_.data(), buf_.size());
        out.write({addr, buf_.size(), false});
        buf_.clear();
    }
    void run() {
        ctx_.guard([&] {
            produce(*this);
            submit();
            out.write({0, 0, true});
        });
    }
    Context& ctx_;
    func::GpuMemory& mem_;
    std::vector<uint8_t> buf_;
    uint64_t slot_ = 0;
};

// --- Command processor ---------------------------------------------------------------

class CommandProcessor : public sc_core::sc_module, public MemSink {
  public:
    CommandProcessor(sc_core::sc_module_name n, Gpu& gpu, sc_core::sc_fifo<Submission>& in)
        : sc_module(n), g_(gpu), ctx_(gpu.ctx_), in_(in) {
        const auto& c = gpu.cfg_;
        packet_cycles_ = uint64_t(c.cp_packet_cycles);
        draw_cycles_ = uint64_t(c.cp_draw_cycles);
        prefetch_ = uint64_t(c.cp_prefetch_lines);
        copy_rate_ = uint64_t(c.copy_bytes_per_clock);
        clear_rate_ = uint64_t(c.rop_pixels_per_clock) * 4;
        shift_ = uint32_t(std::countr_zero(uint64_t(c.l2_line)));
        block_ = &ctx_.block(basename(), ctx_.core, "decoding packets", {"fetch", "draw", "copy"});
        copy_ = &ctx_.block("copy", ctx_.core, "copying, uploading and clearing", {"memory"});
        packets_ =
            &ctx_.stats.add(std::string(basename()) + ".packets", "packets", "packets decoded");
        SC_HAS_PROCESS(CommandProcessor);
        SC_THREAD(run);
        set_stack_size(kThreadStack);
    }

    void mem_response(uint64_t line, Tick) override {
        arrived_[line] = 1;
        fetch_ev_.notify(sc_core::SC_ZERO_TIME);
    }
    void draw_progress(DrawState* d) {
        if (d->raster_done && d->warps_retired == d->fragment_warps &&
            d->done_prefix == d->batch_done.size())
            draw_done_.notify(sc_core::SC_ZERO_TIME);
    }

  private:
    // Waits until the command buffer's bytes [0, end) have arrived, keeping
    // `prefetch_` lines in flight ahead.
    void fetch_to(const Submission& s, uint64_t end) {
        const uint64_t first = s.address >> shift_;
        const uint64_t last_needed = ((s.address + end - 1) >> shift_) - first;
        const uint64_t total = ((s.address + s.bytes - 1) >> shift_) - first + 1;
        const uint64_t want = std::min(total, last_needed + 1 + prefetch_);
        const Tick t = ctx_.core.edge_at_or_after(now_tick());
        while (requested_ < want) {
            const Tick ready = g_.l2_->request(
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
        block_->stall("fetch") += ctx_.core.cycle_of(now_tick() - t0);
    }

    void charge(Block& b, uint64_t cycles) {
        ctx_.busy(b, now_tick(), cycles);
        if (cycles) wait(to_time(cycles * ctx_.core.period));
    }

    // The copy engine: reads some lines (waiting for them), writes others
    // (whole lines, posted), at copy_rate_ bytes per clock; the CP waits.
    void copy(const std::vector<uint64_t>& reads, Client rc, const std::vector<uint64_t>& writes,
              Client wc) {
        const Clock& clk = ctx_.core;
        const uint64_t bytes = (reads.size() + writes.size()) << shift_;
        const uint64_t cycles = std::max<uint64_t>(1, (bytes + copy_rate_ - 1) / copy_rate_);
        const Tick t = clk.edge_at_or_after(now_tick());
        for (size_t i = 0; i < reads.size(); ++i)
            waiter_.request(*g_.l2_, {reads[i], false, false, rc},
                            t + (i << shift_) / copy_rate_ * clk.period);
        for (size_t i = 0; i < writes.size(); ++i)
            g_.l2_->request({writes[i], true, true, wc},
                            t + ((reads.size() + i) << shift_) / copy_rate_ * clk.period);
        const Tick t0 = now_tick();
        ctx_.busy(*copy_, t, cycles);
        wait_until(t + cycles * clk.period);
        const Tick t1 = now_tick();
        waiter_.wait_all();
        copy_->stall("memory") += clk.cycle_of(now_tick() - t1);
        block_->stall("copy") += clk.cycle_of(now_tick() - t0);
    }

    void clean_rop_caches() {
        g_.color_->clean(now_tick());
        g_.depth_->clean(now_tick());
    }

    void draw(const gcs::DrawPkt& pkt) {
        func::FunctionalGpu& f = g_.f_;
        const SamplingPlan& plan = g_.plan_;
        const uint64_t key = draw_key(pkt, f.registers(), f.render_targets());
        if (plan.draws) {
            auto it = reps_.find(key);
            if (it != reps_.end()) {
                // A member of a simulated draw's cluster: run it functionally
                // and take the representative's figures scaled by the work.
                f.packet(gcs::Packet(pkt));
                const func::DrawRecord& rec = f.draws().back();
                const double work = draw_work_of(rec);
                Interval iv = scaled(g_.draws_[it->second.draw], work / it->second.work);
                iv.level = "estimated";
                iv.from = int64_t(it->second.draw);
                add_extra(iv);
                g_.draws_.push_back(std::move(iv));
                return;
            }
        }
        bool detailed = g_.mc_->detailed();
        std::string why;
        if (plan.adaptive) {
            auto it = adaptive_.find(key);
            if (it == adaptive_.end()) {
                detailed = true;
                why = "first of its kind: run detailed to learn its indicators";
            } else {
                detailed = it->second.first;
                why = it->second.second;
            }
            g_.mc_->set_detailed(detailed);
        }
        charge(*block_, draw_cycles_);
        Interval iv;
        iv.start = now_tick();
        iv.before = g_.snapshot();
        iv.level = detailed ? "detailed" : "approximate";
        func::DrawRun run(f, pkt);
        DrawState d;
        d.run = &run;
        d.index = g_.draws_.size();
        for (const auto& b : run.vertex_batches()) d.batch_max_id.push_back(b.max_id);
        d.batch_done.assign(run.vertex_batches().size(), 0);
        // Each core's constant cache loads the uniform block.
        const auto& regs = f.registers();
        const uint64_t ua = uint64_t(regs[gcs::REG_UNIFORM_ADDR_LO]) |
                            uint64_t(regs[gcs::REG_UNIFORM_ADDR_HI]) << 32;
        const uint64_t ub = regs[gcs::REG_UNIFORM_SIZE];
        if (ub)
            for (size_t c = 0; c < g_.cores_.size(); ++c)
                for (uint64_t l = ua >> shift_; l <= (ua + ub - 1) >> shift_; ++l)
                    g_.l2_->request({l, false, false, Client::Uniform}, now_tick());
        g_.rop_->begin_draw();
        d.tessellated = run.tessellated();
        if (d.tessellated) {
            if (!g_.ts_)
                fail(
                    "draw at call {}: patches, but the trace's first pass found none and built no "
                    "tessellator",
                    pkt.call_no);
            g_.ts_->in.write({&d});
        }
        g_.vf_->in.write({&d});
        g_.pa_->in.write({&d});
        const Tick t0 = now_tick();
        while (!(d.raster_done && d.warps_retired == d.fragment_warps &&
                 d.done_prefix == d.batch_done.size()))
            wait(draw_done_);
        block_->stall("draw") += ctx_.core.cycle_of(now_tick() - t0);
        run.finish();
        iv.end = now_tick();
        iv.after = g_.snapshot();
        (detailed ? frame_detailed_ : frame_approximate_) = true;
        if (plan.adaptive) {
            // The indicators that approximate timing goes wrong: DRAM buses
            // near their peak, many row conflicts (seen when it ran
            // detailed), or the L2 out of MSHRs. A kind of draw found hot
            // stays detailed.
            const auto& st = ctx_.stats;
            auto delta = [&](const std::string& n) {
                const size_t k = st.index(n);
                return k == std::string::npos ? uint64_t(0) : iv.after[k] - iv.before[k];
            };
            uint64_t bus = 0;
            for (uint32_t c = 0; c < g_.channels(); ++c)
                bus += delta(fmt::format("dram.ch{}.busy", c));
            const double mem_cycles = double(ctx_.mem.cycle_of(iv.end - iv.start)) * g_.channels();
            const double core_cycles = double(ctx_.core.cycle_of(iv.end - iv.start));
            const double util = mem_cycles > 0 ? double(bus) / mem_cycles : 0.0;
            const double mshr =
                core_cycles > 0 ? double(delta("l2.stall.mshr_full")) / core_cycles : 0.0;
            const uint64_t hits = delta("dram.row_hits"), misses = delta("dram.row_misses"),
                           conflicts = delta("dram.row_conflicts");
            const double conflict_rate = hits + misses + conflicts
                                             ? double(conflicts) / double(hits + misses + conflicts)
                                             : 0.0;
            // Loaded read latency (queueing included) against an unloaded
            // row miss (tRCD + CL + the burst).
            const uint64_t reads = delta("dram.reads");
            const dram::Timing& dt = g_.dram_.t;
            const double unloaded = double(dt.rcd + dt.cl + dt.burst);
            const double loaded =
                reads ? double(delta("dram.read_latency_sum") + delta("dram.queue_full_cycles")) /
                            double(reads)
                      : 0.0;
            const double latency = loaded / unloaded;
            const bool hot =
                util > plan.adaptive_dram_utilisation || mshr > plan.adaptive_mshr_stall ||
                (detailed &&
                 (conflict_rate > plan.adaptive_row_conflicts || latency > plan.adaptive_latency));
            auto& slot = adaptive_[key];
            if (!slot.first) {
                slot.first = hot;
                slot.second = fmt::format(
                    "the last draw of its kind ran {}: DRAM buses {:.0f}% busy, {:.0f}% row "
                    "conflicts, reads {:.2f}x the unloaded "
                    "latency, L2 out of MSHRs {:.0f}% of its time ({} the thresholds)",
                    detailed ? "detailed" : "approximate", 100 * util, 100 * conflict_rate, latency,
                    100 * mshr, hot ? "over" : "under");
            }
            g_.choices_.push_back({d.index, detailed, why});
        }
        if (plan.draws) reps_[key] = {d.index, draw_work_of(f.draws().back())};
        g_.draws_.push_back(std::move(iv));
        // Outside draws (uploads, copies, clears, command fetch) the
        // adaptive mode runs detailed: those streams are few and heavy, and
        // the approximate DRAM neither reorders them nor holds their banks.
        if (plan.adaptive) g_.mc_->set_detailed(true);
    }

    static double draw_work_of(const func::DrawRecord& r) {
        const func::Counters& c = r.counters;
        return draw_work(c.vs_lane_instructions, c.ps_lane_instructions,
                         c.tex_nearest_texels + c.tex_bilinear_texels + c.tex_trilinear_texels +
                             c.tex_anisotropic_texels,
                         c.pixels_written, c.rs_quads);
    }

    void add_extra(const Interval& iv) {
        if (extra_.empty()) extra_.assign(iv.after.size(), 0);
        for (size_t i = 0; i < iv.after.size(); ++i) extra_[i] += iv.after[i] - iv.before[i];
        extra_span_ += iv.end - iv.start;
    }

    // Ends the frame being measured at a present.
    void end_frame() {
        frame_.end = now_tick();
        frame_.after = g_.snapshot();
        frame_.level = frame_detailed_ && frame_approximate_ ? "mixed"
                       : frame_approximate_                  ? "approximate"
                                                             : "detailed";
        Interval f = extra_.empty() ? frame_ : combine(frame_, extra_, extra_span_);
        f.level = frame_.level;
        if (warmup(frame_no_)) {
            // It ran only to warm the caches and DRAM rows for the
            // representative after it; its figures are its own
            // representative's, like any other member's.
            f.level = "estimated";
            f.from = g_.plan_.frame_representative[frame_no_];
        }
        g_.frames_.push_back(std::move(f));
        extra_.clear();
        extra_span_ = 0;
        frame_detailed_ = frame_approximate_ = false;
        frame_ = Interval{now_tick(), 0, g_.snapshot(), {}};
    }

    // A frame that frame sampling leaves out: everything runs functionally.
    // Frame sampling simulates the frame before each representative too, so
    // that the representative starts with the caches and open rows it would
    // have had: the frames run functionally leave no trace in the timing
    // model's state.
    bool warmup(uint32_t frame) const {
        const auto& fr = g_.plan_.frame_representative;
        return frame + 1 < fr.size() && fr[frame] != int64_t(frame) &&
               fr[frame + 1] == int64_t(frame) + 1;
    }

    void skip(gcs::Packet&& p, int64_t rep) {
        func::FunctionalGpu& f = g_.f_;
        const bool present = std::holds_alternative<gcs::PresentPkt>(p);
        const bool is_draw = std::holds_alternative<gcs::DrawPkt>(p);
        f.packet(std::move(p));
        if (is_draw) {
            Interval iv;
            iv.level = "estimated";
            g_.draws_.push_back(std::move(iv));
        }
        if (present) {
            Interval iv;
            iv.level = "estimated";
            iv.from = rep;
            g_.frames_.push_back(std::move(iv));
            ++frame_no_;
            frame_ = Interval{now_tick(), 0, g_.snapshot(), {}};
        }
    }

    void execute(const gcs::Packet& p) {
        func::FunctionalGpu& f = g_.f_;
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
                    copy(rd, Client::Command, wr, x.client);
                } else if constexpr (std::is_same_v<T, gcs::WriteSurfacePkt>) {
                    f.execute(p);
                    rect_lines(x.dst, int32_t(x.x), int32_t(x.y), x.w, x.h, shift_, wr);
                    copy(rd, Client::Command, wr, x.client);
                } else if constexpr (std::is_same_v<T, gcs::ClearPkt>) {
                    f.execute(p);
                    const auto& t = f.render_targets();
                    const Clock& clk = ctx_.core;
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
                        if (t.stencil.address != t.depth.address)
                            surface_lines(t.stencil, shift_, dl);
                        for (uint64_t l : dl) lines.emplace_back(l, Client::Depth);
                        pixels = std::max(pixels, slots(t.depth));
                    }
                    // A clear writes whole lines at four times the ROP's pixel rate.
                    const uint64_t cycles =
                        std::max<uint64_t>(1, (pixels + clear_rate_ - 1) / clear_rate_);
                    const Tick t0 = clk.edge_at_or_after(now_tick());
                    for (size_t i = 0; i < lines.size(); ++i)
                        g_.l2_->request(
                            {lines[i].first, true, true, lines[i].second},
                            t0 + i * cycles / std::max<size_t>(1, lines.size()) * clk.period);
                    ctx_.busy(*copy_, t0, cycles);
                    wait_until(t0 + cycles * clk.period);
                    block_->stall("copy") += cycles;
                } else if constexpr (std::is_same_v<T, gcs::GenerateMipmapPkt>) {
                    clean_rop_caches();
                    f.execute(p);
                    for (uint32_t face = 0; face < x.desc.faces; ++face)
                        for (uint32_t l = 0; l + 1 < x.desc.levels; ++l) {
                            surface_lines(x.desc.level_surface(l, face), shift_, rd);
                            surface_lines(x.desc.level_surface(l + 1, face), shift_, wr);
                        }
                    copy(rd, Client::Texture, wr, Client::Texture);
                } else if constexpr (std::is_same_v<T, gcs::CopySurfacePkt>) {
                    clean_rop_caches();
                    f.execute(p);
                    // The source rectangle's sample slots (a resolve reads every sample).
                    const gcs::SampleGrid g = x.src.grid();
                    rect_lines(x.src, x.src_x * int32_t(g.x), x.src_y * int32_t(g.y),
                               x.source_w() * g.x, x.source_h() * g.y, shift_, rd);
                    rect_lines(x.dst, x.dst_x, x.dst_y, x.w, x.h, shift_, wr);
                    copy(rd, x.aspects ? Client::Depth : Client::Color, wr, x.client);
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

    void run() {
        ctx_.guard([&] {
            frame_ = Interval{0, 0, g_.snapshot(), {}};
            for (;;) {
                const Submission s = in_.read();
                if (s.end) break;
                arrived_.assign(((s.address + s.bytes - 1) >> shift_) - (s.address >> shift_) + 1,
                                0);
                requested_ = consumed_ = 0;
                uint64_t off = 0;
                while (off < s.bytes) {
                    size_t used = 0;
                    gcs::Packet p = gcs::decode(g_.f_.memory().at(s.address + off, s.bytes - off),
                                                s.bytes - off, used,
                                                fmt::format("command buffer at 0x{:x}", s.address));
                    const auto& fr = g_.plan_.frame_representative;
                    if (frame_no_ < fr.size() && fr[frame_no_] != int64_t(frame_no_) &&
                        !warmup(frame_no_)) {
                        off += used;
                        skip(std::move(p), fr[frame_no_]);
                        continue;
                    }
                    fetch_to(s, off + used);
                    off += used;
                    ++*packets_;
                    charge(*block_, packet_cycles_);
                    execute(p);
                }
            }
            // Everything the GPU still holds goes out, then the run ends.
            clean_rop_caches();
            g_.total_.end = now_tick();
            g_.total_.after = g_.snapshot();
            sc_core::sc_stop();
        });
    }

    Gpu& g_;
    Context& ctx_;
    sc_core::sc_fifo<Submission>& in_;
    uint64_t packet_cycles_, draw_cycles_, prefetch_, copy_rate_, clear_rate_;
    uint32_t shift_;
    std::vector<uint8_t> arrived_;
    uint64_t requested_ = 0, consumed_ = 0;
    sc_core::sc_event fetch_ev_, draw_done_;
    MemWaiter waiter_;
    Interval frame_;
    uint32_t frame_no_ = 0;
    bool frame_detailed_ = false, frame_approximate_ = false;
    std::vector<uint64_t> extra_;  // extrapolated draws' statistics in this frame
    Tick extra_span_ = 0;
    struct Rep {
        size_t draw;
        double work;
    };
    std::unordered_map<uint64_t, Rep> reps_;  // draw sampling
    std::unordered_map<uint64_t, std::pair<bool, std::string>>
        adaptive_;  // adaptive: next time detailed?, why
    Block *block_, *copy_;
    uint64_t* packets_;
};

// --- The GPU ---------------------------------------------------------------------------

Gpu::Gpu(const config::GpuConfig& cfg, func::FunctionalGpu& functional, const TraceUsage& usage)
    : cfg_(cfg), f_(functional), usage_(usage) {
    if (cfg.fidelity == "functional")
        fail("the SystemC GPU runs at the approximate or detailed fidelity, not functional");
    ::setenv("SYSTEMC_DISABLE_COPYRIGHT_MESSAGE", "1", 1);
    sc_core::sc_set_time_resolution(1, sc_core::SC_FS);
    sc_core::sc_report_handler::set_actions(sc_core::SC_INFO, sc_core::SC_DO_NOTHING);
    dram_ = dram::from_config(cfg);
    ctx_.core = Clock::from_mhz("core", cfg.core_clock_mhz);
    ctx_.mem = Clock::from_ps("memory", dram_.org.tck_ps);
    events_ = std::make_unique<EventQueue>("events");
    ctx_.events = events_.get();
    const bool detailed = cfg.fidelity == "detailed";  // adaptive switches it per draw
    mc_ = std::make_unique<MemoryController>("dram", ctx_, dram_, detailed, uint32_t(cfg.l2_line));
    l2_ = std::make_unique<CacheModule>(
        "l2", ctx_, ctx_.core,
        cache_params(cfg.l2_kb, cfg.l2_ways, cfg.l2_line, cfg.l2_replacement, cfg.l2_latency,
                     cfg.l2_ports, cfg.l2_mshrs, Client::Other),
        mc_.get());
    color_ = std::make_unique<CacheModule>(
        "color_cache", ctx_, ctx_.core,
        cache_params(cfg.rop_color_cache_kb, cfg.rop_cache_ways, cfg.l2_line, cfg.l2_replacement, 1,
                     4, cfg.rop_cache_mshrs, Client::Color),
        l2_.get());
    depth_ = std::make_unique<CacheModule>(
        "depth_cache", ctx_, ctx_.core,
        cache_params(cfg.rop_depth_cache_kb, cfg.rop_cache_ways, cfg.l2_line, cfg.l2_replacement, 1,
                     4, cfg.rop_cache_mshrs, Client::Depth),
        l2_.get());
    host_ = std::make_unique<Host>("host", ctx_, f_.memory());
    cp_ = std::make_unique<CommandProcessor>("cp", *this, host_->out);
    auto progress = [this](DrawState* d) { cp_->draw_progress(d); };
    rop_ = std::make_unique<Rop>("rop", ctx_, cfg, *color_, *depth_, progress);
    std::vector<sc_core::sc_fifo<WarpJob>*> queues;
    for (int64_t i = 0; i < cfg.cores; ++i) {
        cores_.push_back(std::make_unique<ShaderCore>(
            fmt::format("core{}", i).c_str(), ctx_, cfg, l2_.get(), rop_->in,
            [this, progress](const WarpJob& j) {
                if (j.kind == WarpJob::Vertex) {
                    pa_->vertex_done(j.draw, j.batch);
                    if (ts_) ts_->progress();
                } else if (j.kind == WarpJob::Control) {
                    ts_->control_done(j.draw, j.batch);
                } else if (j.kind == WarpJob::Evaluation) {
                    pa_->evaluation_done(j.draw, j.batch);
                }
                progress(j.draw);
            },
            usage.textures));
        queues.push_back(&cores_.back()->in);
    }
    vf_dist_ = std::make_unique<Distributor>(queues);
    rs_dist_ = std::make_unique<Distributor>(queues);
    rs_ = std::make_unique<Rasterizer>("raster", ctx_, cfg, *depth_, *rs_dist_, progress);
    pa_ = std::make_unique<PrimitiveAssembly>("clip", ctx_, cfg, rs_->in);
    if (usage.tessellation) {
        // Only a trace that draws patches gets a tessellator.
        ts_dist_ = std::make_unique<Distributor>(queues);
        ts_ = std::make_unique<Tessellator>("tessellator", ctx_, cfg, *ts_dist_, *pa_);
    }
    vf_ = std::make_unique<VertexFetch>("vertex_fetch", ctx_, cfg, l2_.get(), *vf_dist_);
}

Gpu::~Gpu() = default;

void Gpu::enable_timeline(const TimelineOptions& o) {
    tl_opts_ = std::make_unique<TimelineOptions>(o);
    ctx_.batches.on = o.max_batches > 0;
    ctx_.batches.max = o.max_batches;
    for (const auto& b : ctx_.blocks) {
        tl_counters_.push_back(ctx_.stats.index(b.name + ".busy"));
        tl_counter_names_.push_back(b.name);
    }
    for (uint32_t c = 0; c < dram_.org.channels; ++c) {
        tl_counters_.push_back(ctx_.stats.index(fmt::format("dram.ch{}.bytes", c)));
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
    for (uint32_t c = 0; c < dram_.org.channels; ++c)
        tl_gauges_.push_back({"DRAM queue (bursts)", fmt::format("dram.ch{}", c),
                              [this, c] { return double(mc_->queued(c)); }});
    for (size_t i = 0; i < cores_.size(); ++i) {
        ShaderCore* core = cores_[i].get();
        tl_gauges_.push_back({"warps resident", fmt::format("core{}", i),
                              [core] { return double(core->resident_warps()); }});
    }
}

void Gpu::timeline_sample() {
    const std::vector<uint64_t> s = snapshot();
    std::vector<uint64_t> v(tl_counters_.size());
    for (size_t i = 0; i < v.size(); ++i) v[i] = s[tl_counters_[i]];
    std::vector<double> g(tl_gauges_.size());
    for (size_t i = 0; i < g.size(); ++i) g[i] = tl_gauges_[i].read();
    tl_->close(now_tick(), v, g);
    // The next window ends at the first observation at or after the next
    // multiple of the (possibly doubled) interval.
    time_observer.next = (now_tick() / tl_->interval() + 1) * tl_->interval();
}

std::vector<uint64_t> Gpu::snapshot() {
    mc_->sync_stats();
    return ctx_.stats.snapshot();
}

void Gpu::run(std::function<void(gcs::PacketSink&)> produce, const SamplingPlan& plan) {
    plan_ = plan;
    plan_.adaptive = cfg_.fidelity == "adaptive";
    if (plan_.adaptive) mc_->set_detailed(true);
    host_->produce = std::move(produce);
    total_.before = ctx_.stats.snapshot();
    if (tl_opts_) {
        if (!plan_.frame_representative.empty() || plan_.draws)
            fail("--timeline needs a run without sampling");
        std::vector<uint64_t> start(tl_counters_.size());
        for (size_t i = 0; i < start.size(); ++i) start[i] = total_.before[tl_counters_[i]];
        tl_ = std::make_unique<TimelineWindows>(ctx_.core.tick_of(tl_opts_->interval_cycles),
                                                tl_opts_->max_windows, start, 0);
        time_observer.fn = [](void* g) { static_cast<Gpu*>(g)->timeline_sample(); };
        time_observer.arg = this;
        time_observer.next = tl_->interval();
    }
    sc_core::sc_start();
    if (ctx_.error) std::rethrow_exception(ctx_.error);
    if (total_.after.empty())
        fail("the simulation stopped before the command stream ended (a deadlock in the model)");
    if (tl_) {
        time_observer = {};
        // The last window ends with the run, on the run's own final figures.
        std::vector<uint64_t> v(tl_counters_.size());
        for (size_t i = 0; i < v.size(); ++i) v[i] = total_.after[tl_counters_[i]];
        std::vector<double> g(tl_gauges_.size());
        for (size_t i = 0; i < g.size(); ++i) g[i] = tl_gauges_[i].read();
        tl_->close(total_.end, v, g);
    }
    // With sampling, the whole run is the sum of its frames, extrapolated ones included.
    bool estimated = false;
    for (const auto& d : draws_) estimated |= d.level == "estimated";
    for (const auto& f : frames_)
        estimated |= f.level == "estimated";  // a warm-up frame's draws ran detailed
    if (estimated) {
        Interval t;
        t.level = "estimated";
        t.before.assign(total_.after.size(), 0);
        t.after.assign(total_.after.size(), 0);
        for (size_t i = 0; i < frames_.size(); ++i) {
            const Interval& f = frames_[i].from >= 0 && frames_[i].level == "estimated"
                                    ? frames_[size_t(frames_[i].from)]
                                    : frames_[i];
            if (f.after.empty()) continue;
            t.end += f.end - f.start;
            for (size_t k = 0; k < f.after.size(); ++k) t.after[k] += f.after[k] - f.before[k];
        }
        total_ = std::move(t);
    }
}

std::string Gpu::topology() const {
    std::string s;
    s += fmt::format("host -> cp (command buffers in GPU memory, {} in flight)\n", kRingSlots - 2);
    s += fmt::format(
        "cp -> vertex_fetch -> core0..core{} (vertex) -> clip -> raster -> core0..core{} "
        "(fragment) -> rop\n",
        cores_.size() - 1, cores_.size() - 1);
    if (ts_)
        s += fmt::format(
            "core0..core{0} (vertex) -> tessellator -> core0..core{0} (control) -> tessellator -> "
            "core0..core{0} (evaluation) -> clip\n",
            cores_.size() - 1);
    else
        s += "no tessellator: the trace draws no patches\n";
    if (usage_.textures)
        for (size_t i = 0; i < cores_.size(); ++i)
            s += fmt::format("core{} <-> core{}_tex -> core{}_tex_l1 -> l2\n", i, i, i);
    else
        s += "no texture units: no program of the trace samples a texture\n";
    s += "vertex_fetch -> vertex_l1 -> l2\nraster, rop -> depth_cache -> l2\nrop -> color_cache -> "
         "l2\ncp, copy -> l2\n";
    s += fmt::format("l2 -> dram ({} channels, {})\n", dram_.org.channels,
                     cfg_.fidelity == "detailed" ? "bank timing" : "row-outcome latency");
    return s;
}

std::vector<std::string> Gpu::blocks_built() const {
    std::vector<std::string> out;
    for (const auto& b : ctx_.blocks) out.push_back(b.name);
    return out;
}

}  // namespace gpusim::gpu

namespace gpusim::gpu {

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
                 {"draws", draws_.size()},
                 {"batch_spans", ctx_.batches.spans.size()},
                 {"batch_spans_truncated", ctx_.batches.truncated},
                 {"frames", frames_.size()}})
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
    for (size_t b = 0; b < nb; ++b) busy_idx[b] = ctx_.stats.index(ctx_.blocks[b].name + ".busy");
    struct Stretch {
        std::string name;
        Tick start, end;
        const std::vector<uint64_t>*before, *after;
    };
    std::vector<Stretch> stretches;
    const bool per_frame = draws_.size() > tl_opts_->max_draws;
    const std::vector<Interval>& units = per_frame ? frames_ : draws_;
    const std::vector<uint64_t>* prev = &total_.before;
    Tick prev_end = total_.start;
    for (size_t i = 0; i < units.size(); ++i) {
        const Interval& d = units[i];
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
                 {{"level", d.level}, {"core_cycles", ctx_.core.cycle_of(d.end - d.start)}}}});
        prev = &d.after;
        prev_end = d.end;
    }
    stretches.push_back({"between draws", prev_end, total_.end, prev, &total_.after});
    for (const auto& s : stretches)
        for (size_t b = 0; b < nb; ++b)
            busy_span(kDraws, b, s.name, s.start, std::max(s.start, s.end),
                      (*s.after)[busy_idx[b]] - (*s.before)[busy_idx[b]]);
    for (size_t i = 0; i < frames_.size(); ++i)
        if (!frames_[i].after.empty())
            ev({{"name", fmt::format("frame {} presented", i)},
                {"ph", "i"},
                {"s", "g"},
                {"pid", kDraws},
                {"tid", 0},
                {"ts", us(frames_[i].end)}});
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
