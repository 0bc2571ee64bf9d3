// The functional GPU: packets in order, state, clears, presents and each draw run to its end.

#include "func/pipeline.hpp"

#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>
#include <GLES3/gl32.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <deque>
#include <thread>
#include <unordered_map>

#include "common/error.hpp"
#include "func/surface_ops.hpp"
#include "func/texel.hpp"

namespace gpusim::func {

using namespace gcs;

const shader::NativeProgram& ProgramCache::get(const ProgramPkt& p) {
    static std::map<std::string, std::unique_ptr<shader::NativeProgram>> cache;
    std::string key = std::to_string(p.dialect);
    for (const auto& s : p.shaders) key += "\x01" + std::to_string(s.stage) + "\x02" + s.source;
    for (const auto& b : p.attrib_bindings)
        key += "\x03" + b.name + "=" + std::to_string(b.location);
    auto it = cache.find(key);
    if (it != cache.end()) return *it->second;
    std::vector<shader::ShaderSource> srcs;
    for (const auto& s : p.shaders)
        srcs.push_back({static_cast<shader::Stage>(s.stage), s.source, s.label});
    std::map<std::string, uint32_t> bindings;
    for (const auto& b : p.attrib_bindings) bindings[b.name] = b.location;
    auto linked = shader::link_program(srcs, bindings, static_cast<shader::Dialect>(p.dialect));
    auto np = std::make_unique<shader::NativeProgram>(
        shader::compile_native(linked, fmt::format("program {}", p.id)));
    return *(cache[key] = std::move(np));
}

FunctionalGpu::FunctionalGpu(const PipelineConfig& cfg, FrameSink* frames)
    : cfg_(cfg), frame_sink_(frames), tex_(mem_, cfg.aniso), rop_(mem_, hiz_) {
    if (cfg_.warp_width % 4 || cfg_.warp_width == 0 || cfg_.warp_width > isa::kMaxWarpWidth)
        fail("warp width {} must be a multiple of 4 up to {}", cfg_.warp_width, isa::kMaxWarpWidth);
    if (cfg_.subpixel_bits < 1 || cfg_.subpixel_bits > 12)
        fail("subpixel bits {} must be from 1 to 12", cfg_.subpixel_bits);
    if (cfg_.threads > 1) workers_ = std::make_unique<WorkerPool>(cfg_.threads);
}

FunctionalGpu::~FunctionalGpu() = default;

bool FunctionalGpu::use_early_z(const isa::Program& fs, const RegisterFile& regs) {
    // gl_SampleMask can drop samples after shading (GL 4.6 §17.3.3).
    return !fs.discards && !fs.writes_depth && regs[REG_ALPHA_TO_COVERAGE] == 0 &&
           fs.output(isa::Builtin::SampleMask) == nullptr;
}

void FunctionalGpu::packet(Packet&& pkt) {
    if (auto* d = std::get_if<DrawPkt>(&pkt)) {
        if (rendering()) return draw(*d);
        DrawRecord r;
        r.call_no = d->call_no;
        r.frame = frame_index_;
        r.program = regs_[REG_PROGRAM];
        r.mode = d->mode;
        r.count = d->count;
        r.instances = d->instances;
        r.rendered = false;
        return record(std::move(r));
    }
    if (!rendering() &&
        (std::holds_alternative<ClearPkt>(pkt) || std::holds_alternative<CopySurfacePkt>(pkt) ||
         std::holds_alternative<GenerateMipmapPkt>(pkt)))
        return;
    execute(pkt);
}

// Fragment warps shaded together before the ROP takes them in order: up to
// this many quads (a fixed number, so that the order of the work, and with
// it every result, is the same at any thread count).
static constexpr size_t kShadeBatchQuads = 2048;

void FunctionalGpu::draw(const DrawPkt& d) {
    DrawRun run(*this, d);
    const uint32_t threads = workers_ ? workers_->size() : 1;
    // fn(piece, worker) for each of n independent pieces of the draw.
    auto each = [&](size_t n, const std::function<void(size_t, uint32_t)>& fn) {
        if (threads > 1 && n > 1) {
            run.prepare_workers(threads);
            workers_->run(n, fn);
        } else {
            for (size_t i = 0; i < n; ++i) fn(i, 0);
        }
    };
    each(run.vertex_batches().size(),
         [&](size_t b, uint32_t worker) { run.shade_vertices(b, nullptr, worker); });
    if (run.tessellated()) {
        for (size_t w = 0; w < run.num_control_warps(); ++w) run.shade_control(w, nullptr);
        for (size_t p = 0; p < run.num_patches(); ++p) run.tessellate(p);
        run.close_domain_batch();
        for (size_t b = 0; b < run.domain_batches().size(); ++b) run.shade_evaluation(b, nullptr);
    }
    if (run.has_geometry()) {
        for (size_t w = 0; w < run.num_geometry_warps(); ++w) {
            run.shade_geometry(w, nullptr);
            run.release_geometry(w);
        }
    }
    // Shading reads nothing the ROP writes, and, with the depth and stencil
    // tests early or off, the rasterizer's tests read nothing the ROP
    // writes: warps of many primitives shade together. Late tests feed the
    // hierarchical Z that the next primitive's quads are tested against, so
    // each primitive's warps finish first; and a draw that samples its own
    // render target (a feedback loop, undefined in GL 4.6 §9.3.1) shades
    // and writes one warp at a time, as the warps come.
    const bool feedback = run.feedback();
    const size_t batch_warps =
        feedback ? 1 : std::max<size_t>(1, kShadeBatchQuads / (run.warp_width() / 4));
    // With the tests early or off and no feedback, the ROP only writes
    // colour, which neither the rasterizer nor shading reads: a round of
    // warps shades and goes through the ROP on the host threads while this
    // one rasterizes the next round (the pool's pieces: each warp's
    // shading, then the ROP parts, each taking the round's warps in order
    // as they are shaded).
    const bool pipelined = threads > 1 && run.rop_ahead_allowed();
    if (pipelined) {
        run.prepare_workers(threads, false);
        run.prepare_rop_parts(threads);
    }
    std::vector<FragmentWarp>* filling = &warps_;
    std::vector<FragmentWarp>* shading = &warps_next_;
    std::unique_ptr<std::atomic<bool>[]> shaded;
    std::atomic<bool> failed{false};
    if (pipelined) shaded.reset(new std::atomic<bool>[batch_warps]);
    bool in_pool = false;
    auto wait_round = [&] {
        if (!in_pool) return;
        in_pool = false;
        workers_->wait();
    };
    size_t ready = 0;
    auto start_round = [&] {
        wait_round();
        if (!ready) return;
        for (size_t i = 0; i < ready; ++i) {
            run.capture_primitives((*filling)[i]);
            shaded[i].store(false, std::memory_order_relaxed);
        }
        std::swap(filling, shading);
        const size_t n = ready;
        ready = 0;
        std::vector<FragmentWarp>& ws = *shading;
        std::atomic<bool>* done = shaded.get();
        workers_->start(n + threads,
                        [&run, &ws, &failed, n, threads, done](size_t i, uint32_t worker) {
                            if (i < n) {
                                try {
                                    run.shade_fragments(ws[i], nullptr, worker);
                                } catch (...) {
                                    failed.store(true);
                                    done[i].store(true, std::memory_order_release);
                                    throw;
                                }
                                done[i].store(true, std::memory_order_release);
                                return;
                            }
                            const uint32_t part = uint32_t(i - n);
                            for (size_t j = 0; j < n; ++j) {
                                while (!done[j].load(std::memory_order_acquire))
                                    std::this_thread::yield();
                                if (failed.load()) return;
                                run.rop_part(ws[j], part, threads);
                            }
                        });
        in_pool = true;
    };
    auto shade = [&] {
        if (pipelined) return start_round();
        each(ready, [&](size_t i, uint32_t worker) {
            run.shade_fragments((*filling)[i], nullptr, worker);
        });
        // The ROP by screen tiles, one part per thread, each part taking the
        // warps in order.
        if (ready)
            each(threads, [&](size_t part, uint32_t) {
                for (size_t i = 0; i < ready; ++i)
                    run.rop_tiles((*filling)[i], uint32_t(part), threads);
            });
        ready = 0;
    };
    auto take = [&](bool flush) {
        for (;;) {
            if (ready == filling->size()) filling->emplace_back();
            if (!run.next_fragment_warp((*filling)[ready], flush)) return;
            if (++ready == batch_warps) shade();
        }
    };
    try {
        for (size_t k = 0; k < run.num_primitives(); ++k) {
            run.primitive(k);
            take(false);
            if (run.late_tests()) shade();
        }
        take(true);
        shade();
        wait_round();
    } catch (...) {
        // The round in the pool came first: its error is the one a serial
        // run meets (and the pool must be done with the draw before it goes).
        wait_round();
        throw;
    }
    run.finish();
}

void FunctionalGpu::execute(const Packet& pkt) {
    std::visit(
        [&](const auto& p) {
            using T = std::decay_t<decltype(p)>;
            if constexpr (std::is_same_v<T, MarkerPkt>) {
            } else if constexpr (std::is_same_v<T, WriteMemPkt>) {
                mem_.write(p.address, p.data.data(), p.data.size());
            } else if constexpr (std::is_same_v<T, WriteSurfacePkt>) {
                write_surface(mem_, p);
                rop_.invalidate(p.dst.address);
            } else if constexpr (std::is_same_v<T, SetRegsPkt>) {
                if (uint64_t(p.first) + p.values.size() > kNumRegs)
                    fail("SET_REGS writes registers {}..{}, past the last ({})", p.first,
                         p.first + p.values.size(), kNumRegs);
                std::copy(p.values.begin(), p.values.end(), regs_.begin() + p.first);
            } else if constexpr (std::is_same_v<T, ProgramPkt>) {
                programs_[p.id] = &ProgramCache::get(p);
            } else if constexpr (std::is_same_v<T, TexturePkt>) {
                tex_.bind(p.slot, p.desc);
            } else if constexpr (std::is_same_v<T, RenderTargetsPkt>) {
                targets_ = p;
            } else if constexpr (std::is_same_v<T, MoreColorTargetsPkt>) {
                more_targets_ = p;
            } else if constexpr (std::is_same_v<T, DrawPkt>) {
                fail("internal error: a draw outside DrawRun");
            } else if constexpr (std::is_same_v<T, ClearPkt>) {
                clear(p);
            } else if constexpr (std::is_same_v<T, GenerateMipmapPkt>) {
                generate_mipmaps(mem_, p.desc);
            } else if constexpr (std::is_same_v<T, CopySurfacePkt>) {
                copy_surface(mem_, p);
                rop_.invalidate(p.dst.address);
            } else if constexpr (std::is_same_v<T, PresentPkt>) {
                present(p);
            } else if constexpr (std::is_same_v<T, SnapshotPkt>) {
                if (frame_sink_) frame_sink_->snapshot(p.call_no, read_frame(mem_, p.color));
            } else if constexpr (std::is_same_v<T, QueryPkt>) {
                query(p);
            }
        },
        pkt);
}

void FunctionalGpu::clear(const ClearPkt& p) {
    RopState rs = RopState::from(regs_, targets_);
    rs.more_color = more_targets_.color;
    rop_.set_state(rs);
    rop_.reset_counters();
    rop_.clear(p.mask, p.color, p.depth, p.stencil);
    Counters c;
    c.clears = rop_.counters().clears;
    c.cleared_pixels = rop_.counters().cleared_pixels;
    frame_counters_.add(c);
    totals_.add(c);
}

void FunctionalGpu::record(DrawRecord&& r) {
    frame_counters_.add(r.counters);
    totals_.add(r.counters);
    // The open queries count the draw: samples past the per-fragment tests
    // (GL 4.6 §17.3.5, Occlusion Queries); primitives out of the last vertex
    // processing stage (Primitive Queries: the geometry shader's, the
    // tessellator's or the assembled ones).
    for (auto& [target, q] : open_queries_) {
        if (!r.rendered) q.counted = false;
        const Counters& c = r.counters;
        switch (QueryTarget(target)) {
            case QueryTarget::SamplesPassed:
            case QueryTarget::AnySamplesPassed:
            case QueryTarget::AnySamplesPassedConservative:
                q.count += c.samples_passed;
                break;
            case QueryTarget::PrimitivesGenerated:
                q.count += c.gs_invocations ? c.gs_primitives
                           : c.ts_patches   ? c.ts_primitives
                                            : c.ia_primitives;
                break;
            default:
                break;
        }
    }
    draws_.push_back(std::move(r));
}

void FunctionalGpu::query(const QueryPkt& p) {
    switch (p.kind) {
        case QueryPkt::Begin: {
            if (open_queries_.count(p.target))
                fail("QUERY BEGIN (call {}): a query of target 0x{:x} is already active", p.call_no,
                     p.target);
            QueryRecord q;
            q.number = next_query_++;
            q.id = p.id;
            q.target = p.target;
            q.begin_call = p.call_no;
            open_queries_[p.target] = q;
            break;
        }
        case QueryPkt::End: {
            auto it = open_queries_.find(p.target);
            if (it == open_queries_.end())
                fail("QUERY END (call {}): no query of target 0x{:x} is active", p.call_no,
                     p.target);
            QueryRecord q = it->second;
            open_queries_.erase(it);
            q.end_call = p.call_no;
            last_query_of_id_[q.id] = q.number;
            queries_.push_back(std::move(q));
            break;
        }
        case QueryPkt::Counter: {
            QueryRecord q;
            q.number = next_query_++;
            q.id = p.id;
            q.target = p.target;
            q.begin_call = q.end_call = p.call_no;
            last_query_of_id_[q.id] = q.number;
            queries_.push_back(std::move(q));
            break;
        }
        case QueryPkt::Readback: {
            auto it = last_query_of_id_.find(p.id);
            frame_readbacks_.push_back({p.call_no, p.id, p.captured,
                                        it == last_query_of_id_.end() ? -1 : int64_t(it->second)});
            break;
        }
    }
}

void FunctionalGpu::present(const PresentPkt& p) {
    if (p.color.samples > 1)
        fail(
            "PRESENT of a {}-sample surface: a display shows single-sample ones (resolve it with "
            "COPY_SURFACE)",
            p.color.samples);
    FrameRecord f;
    f.rendered = rendering();
    f.index = frame_index_++;
    f.present_call = p.call_no;
    f.width = p.color.width;
    f.height = p.color.height;
    f.first_draw = frame_first_draw_;
    f.num_draws = draws_.size() - frame_first_draw_;
    f.first_query = frame_first_query_;
    f.num_queries = queries_.size() - frame_first_query_;
    f.readbacks = std::move(frame_readbacks_);
    frame_readbacks_.clear();
    f.totals = frame_counters_;
    frames_.push_back(f);
    frame_first_draw_ = draws_.size();
    frame_first_query_ = queries_.size();
    frame_counters_ = Counters{};
    if (frame_sink_) {
        if (f.rendered && frame_sink_->wants(f.index))
            frame_sink_->frame(f.index, read_frame(mem_, p.color));
        else
            frame_sink_->not_read(f.index);
    }
    if (on_frame) on_frame(f.index);
}

void FunctionalGpu::account_shader(const isa::ExecStats& s, bool vertex, Counters& c) {
    auto cls = [&](isa::OpClass k) { return s.warp_instructions.by_class[static_cast<size_t>(k)]; };
    if (vertex) {
        c.vs_alu += cls(isa::OpClass::Alu);
        c.vs_sfu += cls(isa::OpClass::Sfu);
        c.vs_texture += cls(isa::OpClass::Texture);
        c.vs_branch += cls(isa::OpClass::Branch);
        c.vs_memory += cls(isa::OpClass::Memory);
        c.vs_lane_instructions += s.lane_instructions;
    } else {
        c.ps_alu += cls(isa::OpClass::Alu);
        c.ps_sfu += cls(isa::OpClass::Sfu);
        c.ps_texture += cls(isa::OpClass::Texture);
        c.ps_interp += cls(isa::OpClass::Interp);
        c.ps_branch += cls(isa::OpClass::Branch);
        c.ps_memory += cls(isa::OpClass::Memory);
        c.ps_lane_instructions += s.lane_instructions;
    }
}

}  // namespace gpusim::func
