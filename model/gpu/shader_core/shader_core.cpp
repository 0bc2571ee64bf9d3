#include "gpu/shader_core/shader_core.hpp"

#include "common/error.hpp"

namespace gpusim::gpu {

namespace {
constexpr uint64_t kPending = UINT64_MAX;  // a register whose texture result has not come back
}

ShaderCore::ShaderCore(sc_core::sc_module_name name, Context& ctx, const ShaderCoreParams& p,
                       const TextureUnitParams& tex, bool texture_unit)
    : sc_module(name),
      in("in"),
      to_rop("to_rop"),
      memory("memory"),
      progress("progress"),
      ctx_(ctx),
      p_(p),
      tex_(texture_unit ? std::make_unique<TextureUnit>((std::string(basename()) + "_tex").c_str(),
                                                        ctx, tex, this)
                        : nullptr),
      slots_(size_t(p.warps)),
      regs_free_(p.registers),
      width_(p.warp_width),
      gto_(p.scheduler == config::Scheduler::Gto) {
    if (tex_) tex_->l1().below(memory);
    const std::string n = basename();
    st_.time = ctx.block<CoreStall>(n, ctx.core, "issuing at least one instruction", "shader");
    st_.declare(ctx.stats, n);
    for (size_t c = 0; c < isa::kNumClasses; ++c)
        st_.instructions[c] =
            ctx.stats.add(fmt::format("{}.instructions.{}", n, isa::class_name(isa::OpClass(c))),
                          "warp instructions", "warp instructions issued of this class");
    SC_HAS_PROCESS(ShaderCore);
    SC_THREAD(run);
}

const std::vector<ShaderCore::Decoded>& ShaderCore::decode(const isa::Program& p) {
    auto it = decoded_.find(&p);
    if (it != decoded_.end()) return it->second;
    std::vector<Decoded> out(p.code.size());
    auto ceil_div = [](uint64_t a, uint64_t b) {
        return uint16_t(std::max<uint64_t>(1, (a + b - 1) / b));
    };
    for (size_t i = 0; i < p.code.size(); ++i) {
        const isa::Instr& in = p.code[i];
        Decoded& d = out[i];
        d.cls = isa::op_class(in.op);
        auto src = [&](uint16_t r) {
            if (d.nsrc < d.src.size()) d.src[d.nsrc++] = r;
        };
        auto dst = [&](uint16_t r) {
            if (d.ndst < d.dst.size()) d.dst[d.ndst++] = r;
        };
        switch (d.cls) {
            case isa::OpClass::Alu:
                d.latency = uint16_t(p_.alu_latency);
                d.occupancy = ceil_div(width_, p_.alu_lanes);
                break;
            case isa::OpClass::Sfu:
                d.latency = uint16_t(p_.sfu_latency);
                d.occupancy = ceil_div(width_, p_.sfu_lanes);
                break;
            case isa::OpClass::Interp:
                d.latency = uint16_t(p_.interp_latency);
                d.occupancy = ceil_div(width_, p_.interp_lanes);
                break;
            case isa::OpClass::Branch:
                d.latency = uint16_t(p_.branch_latency);
                d.control = true;
                break;
            case isa::OpClass::Memory:
                d.latency = uint16_t(in.op == isa::Op::LDU ? p_.uniform_latency : p_.local_latency);
                break;
            default:
                break;
        }
        const isa::OpInfo& info = isa::op_info(in.op);
        switch (in.op) {
            case isa::Op::TEX:
            case isa::Op::TXS: {
                const isa::TexOperands& t = p.tex.at(in.imm);
                for (uint32_t k = 0; k < t.num_coords; ++k) src(t.coord[k]);
                for (uint32_t k = 0; k < t.num_extra; ++k) src(t.extra[k]);
                if (t.slot_reg != isa::TexOperands::kNoSlotReg) src(t.slot_reg);
                // TXS writes (width, height) and, where it was given a register
                // of its own, the depth.
                const uint32_t writes =
                    in.op == isa::Op::TXS ? (t.dst[2] != t.dst[0] ? 3u : 2u) : 4u;
                for (uint32_t k = 0; k < writes; ++k) dst(t.dst[k]);
                break;
            }
            case isa::Op::IPA:
                dst(in.dst);
                break;
            case isa::Op::LDU:
                if (in.flags & isa::kLduIndexed) src(in.src[0]);
                if (in.flags & isa::kLduBlockIndexed) src(in.src[1]);
                dst(in.dst);
                break;
            case isa::Op::LDR:
                src(in.src[0]);
                dst(in.dst);
                break;
            case isa::Op::STR:
            case isa::Op::STPO:
                src(in.src[0]);
                src(in.src[1]);
                break;
            default:
                for (uint32_t k = 0; k < info.num_sources; ++k) src(in.src[k]);
                if (d.cls != isa::OpClass::Branch) dst(in.dst);
        }
    }
    return decoded_.emplace(&p, std::move(out)).first->second;
}

void ShaderCore::update_earliest(Slot& w) {
    if (w.next >= w.trace.ops.size()) {
        w.earliest = kPending;
        return;
    }
    const Decoded& d = (*w.code)[w.trace.ops[w.next].pc];
    w.next_cls = d.cls;
    uint64_t e = w.not_before;
    for (uint32_t k = 0; k < d.nsrc; ++k) e = std::max(e, w.ready[d.src[k]]);
    w.earliest = e;
}

uint64_t ShaderCore::issue_ready(Slot& w) const {
    if (w.earliest == kPending) return kPending;
    return std::max(w.earliest, fu_free_[size_t(w.next_cls)]);
}

int ShaderCore::pick(uint64_t c) {
    auto ready = [&](int i) {
        Slot& w = slots_[size_t(i)];
        return w.used && !w.done && issue_ready(w) <= c;
    };
    if (gto_) {
        if (last_ >= 0 && ready(last_)) return last_;
        for (int i : active_)
            if (ready(i)) return i;
        return -1;
    }
    const int n = int(slots_.size());
    for (int k = 1; k <= n; ++k) {
        const int i = (last_ + k + n) % n;
        if (ready(i)) return i;
    }
    return -1;
}

void ShaderCore::issue(int s, uint64_t c) {
    Slot& w = slots_[size_t(s)];
    const isa::WarpTrace::Op& op = w.trace.ops[w.next];
    const Decoded& d = (*w.code)[op.pc];
    fu_free_[size_t(d.cls)] = c + d.occupancy;
    ++st_.instructions[size_t(d.cls)];
    st_.lane_instructions += op.lanes;
    if (d.cls == isa::OpClass::Texture) {
        for (uint32_t k = 0; k < d.ndst; ++k) w.ready[d.dst[k]] = kPending;
        ++w.tex_pending;
        if (!tex_)
            fail("{}: a program samples a texture but the GPU was built without texture units",
                 basename());
        tex_->issue(w.trace, op.tex, ctx_.core.tick_of(c), (uint64_t(s) << 32) | op.pc,
                    &w.job.draw->busy);
    } else {
        for (uint32_t k = 0; k < d.ndst; ++k) w.ready[d.dst[k]] = c + d.latency;
        w.last_write = std::max(w.last_write, c + d.latency);
    }
    if (d.control) w.not_before = c + d.latency;
    last_ = s;
    ++w.next;
    if (w.next == w.trace.ops.size()) {
        if (w.tex_pending == 0) finish(w);
        w.earliest = kPending;
    } else {
        update_earliest(w);
    }
}

void ShaderCore::finish(Slot& w) {
    // Every instruction issued and every result back: last_write is final.
    w.done = true;
    retire_at_ = std::min(retire_at_, w.last_write);
}

void ShaderCore::mem_response(uint64_t tag, Tick at) {
    Slot& w = slots_[size_t(tag >> 32)];
    const Decoded& d = (*w.code)[uint32_t(tag)];
    const uint64_t c = ctx_.core.cycle_at_or_after(at);
    for (uint32_t k = 0; k < d.ndst; ++k) w.ready[d.dst[k]] = c;
    w.last_write = std::max(w.last_write, c);
    --w.tex_pending;
    if (w.next != w.trace.ops.size())
        update_earliest(w);
    else if (w.tex_pending == 0)
        finish(w);
    wake_.notify(sc_core::SC_ZERO_TIME);
}

bool ShaderCore::admit(uint64_t c) {
    if (resident_ == slots_.size()) return false;
    WarpJob j;
    if (have_pending_) {
        j = pending_;
    } else if (!in.nb_read(j)) {
        return false;
    }
    const func::DrawRun& run = *j.draw->run;
    const isa::Program& prog = j.kind == WarpJob::Vertex       ? run.vertex_program()
                               : j.kind == WarpJob::Control    ? run.control_program()
                               : j.kind == WarpJob::Evaluation ? run.evaluation_program()
                               : j.kind == WarpJob::Geometry   ? run.geometry_program()
                                                               : run.fragment_program();
    const uint32_t need = prog.allocated_regs() * width_;
    if (need > regs_free_ && resident_ > 0) {
        // The register file is the limit: the job waits (in order) for a warp to leave.
        if (!have_pending_) ++st_.register_limited;
        pending_ = j;
        have_pending_ = true;
        return false;
    }
    have_pending_ = false;
    size_t s = 0;
    while (slots_[s].used) ++s;
    start(s, j, need, c);
    return true;
}

// Work shaded ahead by a host thread (or now, if none has begun it): its trace.
void ShaderCore::take_shaded(const WarpJob& j, Slot& w) {
    ShadeAhead::Task& t = ctx_.shade->take(j.shading);
    std::swap(w.trace, t.trace);
    ctx_.shade->recycle(&t);
}

void ShaderCore::start(size_t s, const WarpJob& j, uint32_t need, uint64_t c) {
    Slot& w = slots_[s];
    w.used = true;
    w.done = false;
    w.job = j;
    w.started = c;
    w.trace.clear();
    w.trace.line_shift = tex_ ? tex_->line_shift() : 6;
    func::DrawRun& run = *j.draw->run;
    const isa::Program* prog;
    if (j.kind == WarpJob::Vertex) {
        if (j.shading)
            take_shaded(j, w);
        else
            run.shade_vertices(j.batch, &w.trace);
        prog = &run.vertex_program();
        ++st_.vertex_warps;
    } else if (j.kind == WarpJob::Control) {
        run.shade_control(j.batch, &w.trace);
        prog = &run.control_program();
        ++st_.control_warps;
    } else if (j.kind == WarpJob::Evaluation) {
        run.shade_evaluation(j.batch, &w.trace);
        prog = &run.evaluation_program();
        ++st_.evaluation_warps;
    } else if (j.kind == WarpJob::Geometry) {
        run.shade_geometry(j.batch, &w.trace);
        prog = &run.geometry_program();
        ++st_.geometry_warps;
    } else if (j.shading) {
        take_shaded(j, w);
        prog = &run.fragment_program();
        ++st_.fragment_warps;
    } else {
        run.shade_fragments(*j.fragments, &w.trace);
        prog = &run.fragment_program();
        ++st_.fragment_warps;
    }
    w.code = &decode(*prog);
    w.next = 0;
    w.ready.assign(prog->num_regs, 0);
    w.not_before = c + uint64_t(p_.warp_launch_cycles);
    w.last_write = w.not_before;
    w.tex_pending = 0;
    w.regs = std::min(need, regs_free_);
    regs_free_ -= w.regs;
    w.age = age_++;
    ++resident_;
    active_.push_back(int(s));
    if (w.trace.ops.empty()) {
        finish(w);
        w.earliest = kPending;
    } else {
        update_earliest(w);
    }
}

void ShaderCore::run() {
    ctx_.guard([&] {
        const Clock& clk = ctx_.core;
        const uint64_t quantum = p_.quantum_cycles;
        const uint32_t issue_width = p_.issue_width;
        uint64_t c = 0;
        for (;;) {
            wait_until(clk.tick_of(c));
            c = std::max(c, clk.cycle_at_or_after(now_tick()));
            // Finished warps leave, oldest first: vertices to primitive
            // assembly, fragments to the ROP (which may push back).
            for (;;) {
                int best = -1;
                for (size_t i = 0; i < slots_.size(); ++i) {
                    const Slot& w = slots_[i];
                    if (w.used && w.done && w.last_write <= c &&
                        (best < 0 || w.age < slots_[size_t(best)].age))
                        best = int(i);
                }
                if (best < 0) break;
                Slot& w = slots_[size_t(best)];
                if (w.job.kind != WarpJob::Fragment) {
                    const auto kind =
                        w.job.kind == WarpJob::Vertex     ? DrawProgress::VertexBatchShaded
                        : w.job.kind == WarpJob::Control  ? DrawProgress::ControlWarpShaded
                        : w.job.kind == WarpJob::Geometry ? DrawProgress::GeometryWarpShaded
                                                          : DrawProgress::EvaluationBatchShaded;
                    progress.write({kind, w.job.draw, w.job.batch});
                } else if (!to_rop->nb_write({w.job.draw, w.job.fragments, w.job.batch})) {
                    const Tick t0 = now_tick();
                    to_rop->write({w.job.draw, w.job.fragments, w.job.batch});
                    const uint64_t waited = clk.cycle_at_or_after(now_tick()) - clk.cycle_of(t0);
                    st_.time.stall(CoreStall::Output) += waited;
                    st_.resident_warp_cycles += waited * resident_;
                    c = clk.cycle_at_or_after(now_tick());
                }
                if (ctx_.batches.on)
                    ctx_.batches.add(&st_.time.block(), clk.tick_of(w.started), clk.tick_of(c), 0,
                                     (++warps_retired_ << 1) | (w.job.kind == WarpJob::Fragment));
                w.used = false;
                regs_free_ += w.regs;
                --resident_;
                active_.erase(std::find(active_.begin(), active_.end(), best));
                retire_at_ = kPending;
                for (int i : active_)
                    if (slots_[size_t(i)].done)
                        retire_at_ = std::min(retire_at_, slots_[size_t(i)].last_write);
            }
            while (admit(c)) {
            }
            if (resident_ == 0) {
                if (in.num_available() == 0 && !have_pending_)
                    sc_core::wait(in.data_written_event());
                c = clk.cycle_at_or_after(now_tick());
                continue;
            }
            const uint64_t limit = c + quantum;
            bool sync = false, blocked = false;
            while (c < limit && !sync) {
                uint32_t issued = 0;
                DrawState* first = nullptr;  // the cycle is charged to its first warp's draw
                for (; issued < issue_width; ++issued) {
                    const int s = pick(c);
                    if (s < 0) break;
                    if (!first) first = slots_[size_t(s)].job.draw;
                    issue(s, c);
                }
                if (issued) {
                    ++st_.time.busy();
                    Context::charge(first->busy, st_.time.block(), 1);
                    st_.resident_warp_cycles += resident_;
                    ++c;
                } else {
                    // Nothing can issue: skip to the next cycle something can,
                    // charging the gap to what held the warps up.
                    uint64_t next = kPending;
                    bool dep = false, pipe = false;
                    for (int i : active_) {
                        Slot& w = slots_[size_t(i)];
                        if (w.done) {
                            next = std::min(next, std::max(w.last_write, c));
                            continue;
                        }
                        const uint64_t r = issue_ready(w);
                        if (r == kPending) continue;
                        next = std::min(next, r);
                        if (w.earliest <= c)
                            pipe = true;
                        else
                            dep = true;
                    }
                    if (next == kPending) {
                        blocked = true;
                        break;
                    }
                    next = std::min(std::max(next, c + 1), limit);
                    const uint64_t gap = next - c;
                    st_.time.stall(pipe  ? CoreStall::Pipe
                                   : dep ? CoreStall::Dependency
                                         : CoreStall::Texture) += gap;
                    st_.resident_warp_cycles += gap * resident_;
                    c = next;
                }
                if (retire_at_ <= c) sync = true;
                if (resident_ < slots_.size() && (in.num_available() > 0 || have_pending_))
                    sync = true;
            }
            if (blocked) {
                // Every warp waits on a texture result: sleep until one comes
                // back (or new work arrives for a free slot).
                wait_until(clk.tick_of(c));
                bool progress = false;
                for (Slot& w : slots_)
                    if (w.used && (w.done || issue_ready(w) != kPending)) progress = true;
                if (!progress) {
                    if (resident_ < slots_.size() && !have_pending_)
                        sc_core::wait(wake_ | in.data_written_event());
                    else
                        sc_core::wait(wake_);
                }
                const uint64_t now = clk.cycle_at_or_after(now_tick());
                if (now > c) {
                    st_.time.stall(CoreStall::Texture) += now - c;
                    st_.resident_warp_cycles += (now - c) * resident_;
                    c = now;
                }
            }
        }
    });
}

}  // namespace gpusim::gpu
