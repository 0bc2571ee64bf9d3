#include "func/pipeline.hpp"

#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>
#include <GLES3/gl32.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <deque>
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
    : cfg_(cfg),
      frame_sink_(frames),
      tex_(mem_, cfg.aniso),
      rop_(mem_),
      clipper_(cfg.guard_band),
      raster_(cfg.subpixel_bits) {
    if (cfg_.warp_width % 4 || cfg_.warp_width == 0 || cfg_.warp_width > isa::kMaxWarpWidth)
        fail("warp width {} must be a multiple of 4 up to {}", cfg_.warp_width, isa::kMaxWarpWidth);
    if (cfg_.subpixel_bits < 1 || cfg_.subpixel_bits > 12)
        fail("subpixel bits {} must be from 1 to 12", cfg_.subpixel_bits);
}

FunctionalGpu::~FunctionalGpu() = default;

bool FunctionalGpu::use_early_z(const isa::Program& fs, const RegisterFile& regs) {
    return !fs.discards && !fs.writes_depth && regs[REG_ALPHA_TO_COVERAGE] == 0;
}

void FunctionalGpu::packet(Packet&& pkt) {
    if (auto* d = std::get_if<DrawPkt>(&pkt)) {
        DrawRun run(*this, *d);
        for (size_t b = 0; b < run.vertex_batches().size(); ++b) run.shade_vertices(b, nullptr);
        if (run.tessellated()) {
            for (size_t w = 0; w < run.num_control_warps(); ++w) run.shade_control(w, nullptr);
            for (size_t p = 0; p < run.num_patches(); ++p) run.tessellate(p);
            run.close_domain_batch();
            for (size_t b = 0; b < run.domain_batches().size(); ++b)
                run.shade_evaluation(b, nullptr);
        }
        FragmentWarp w;
        auto drain = [&](bool flush) {
            while (run.next_fragment_warp(w, flush)) {
                run.shade_fragments(w, nullptr);
                run.rop(w);
            }
        };
        for (size_t k = 0; k < run.num_primitives(); ++k) {
            run.primitive(k);
            drain(false);
        }
        drain(true);
        run.finish();
        return;
    }
    execute(pkt);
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
    draws_.push_back(std::move(r));
}

void FunctionalGpu::present(const PresentPkt& p) {
    if (p.color.samples > 1)
        fail(
            "PRESENT of a {}-sample surface: a display shows single-sample ones (resolve it with "
            "COPY_SURFACE)",
            p.color.samples);
    FrameRecord f;
    f.index = frame_index_++;
    f.present_call = p.call_no;
    f.width = p.color.width;
    f.height = p.color.height;
    f.first_draw = frame_first_draw_;
    f.num_draws = draws_.size() - frame_first_draw_;
    f.totals = frame_counters_;
    frames_.push_back(f);
    frame_first_draw_ = draws_.size();
    frame_counters_ = Counters{};
    if (frame_sink_) frame_sink_->frame(f.index, read_frame(mem_, p.color));
}

// ---- vertex fetch -------------------------------------------------------

namespace {

float normalize_signed(int64_t v, int bits) {
    return std::max(static_cast<float>(v) / static_cast<float>((int64_t(1) << (bits - 1)) - 1),
                    -1.0f);
}

}  // namespace

void DrawRun::fetch_attribute(uint32_t a, uint32_t index, uint32_t instance, uint32_t out[4],
                              bool integer) {
    const RegisterFile& regs = g_.regs_;
    Counters& c = rec_.counters;
    const uint32_t one = integer ? 1u : f32_bits(1.0f);
    out[0] = out[1] = out[2] = 0;
    out[3] = one;
    if (!(regs[REG_ATTRIB_ENABLE_MASK] & (1u << a))) {
        for (int k = 0; k < 4; ++k) out[k] = regs[attrib_reg(a, AttribReg(ATTRIB_CONST_X + k))];
        return;
    }
    const uint64_t addr = uint64_t(regs[attrib_reg(a, ATTRIB_ADDR_LO)]) |
                          uint64_t(regs[attrib_reg(a, ATTRIB_ADDR_HI)]) << 32;
    const uint32_t fmt = regs[attrib_reg(a, ATTRIB_FORMAT)];
    const uint32_t stride = regs[attrib_reg(a, ATTRIB_STRIDE)];
    const uint32_t divisor = regs[attrib_reg(a, ATTRIB_DIVISOR)];
    const uint32_t type = fmt & 0xffff, comps = (fmt >> 16) & 7;
    const bool norm = (fmt >> 19) & 1, int_attr = (fmt >> 20) & 1;
    const uint32_t element = divisor ? instance / divisor : index;
    const uint64_t base = addr + uint64_t(element) * stride;
    ++c.attribute_fetches;
    const uint32_t size = gcs::gl_type_bytes(type);
    if (!size) fail("vertex attribute {}: type 0x{:x} is not one an attribute can have", a, type);
    if (!g_.mem_.contains(base, uint64_t(size) * comps)) return;  // reads outside memory see zeros
    const uint8_t* p = g_.mem_.at(base, uint64_t(size) * comps);
    for (uint32_t k = 0; k < comps && k < 4; ++k) {
        const uint8_t* q = p + k * size;
        int64_t iv = 0;
        float fv = 0;
        bool is_int_value = true;
        switch (type) {
            case GL_BYTE:
                iv = static_cast<int8_t>(q[0]);
                break;
            case GL_UNSIGNED_BYTE:
                iv = q[0];
                break;
            case GL_SHORT: {
                int16_t v;
                std::memcpy(&v, q, 2);
                iv = v;
                break;
            }
            case GL_UNSIGNED_SHORT: {
                uint16_t v;
                std::memcpy(&v, q, 2);
                iv = v;
                break;
            }
            case GL_INT: {
                int32_t v;
                std::memcpy(&v, q, 4);
                iv = v;
                break;
            }
            case GL_UNSIGNED_INT: {
                uint32_t v;
                std::memcpy(&v, q, 4);
                iv = v;
                break;
            }
            case GL_FIXED: {
                int32_t v;
                std::memcpy(&v, q, 4);
                fv = static_cast<float>(v) / 65536.0f;
                is_int_value = false;
                break;
            }
            case GL_HALF_FLOAT:
            case GL_HALF_FLOAT_OES: {
                uint16_t v;
                std::memcpy(&v, q, 2);
                fv = half_to_float(v);
                is_int_value = false;
                break;
            }
            default: {  // GL_FLOAT
                std::memcpy(&fv, q, 4);
                is_int_value = false;
                break;
            }
        }
        if (integer && int_attr) {
            out[k] = static_cast<uint32_t>(iv);
            continue;
        }
        if (is_int_value) {
            // ES 3.2 §10.3.5: normalized values map to [0, 1] or [-1, 1].
            const bool sgn = type == GL_BYTE || type == GL_SHORT || type == GL_INT;
            const int bits = int(size) * 8;
            if (norm)
                fv = sgn ? normalize_signed(iv, bits)
                         : static_cast<float>(double(iv) / double((uint64_t(1) << bits) - 1));
            else
                fv = static_cast<float>(iv);
        }
        out[k] = f32_bits(fv);
    }
}

void DrawRun::attribute_addresses(size_t batch,
                                  std::vector<std::pair<uint64_t, uint32_t>>& out) const {
    out.clear();
    const RegisterFile& regs = g_.regs_;
    const VertexBatch& b = batches_.at(batch);
    for (const auto& in : vs_->inputs) {
        if (in.builtin != isa::Builtin::None) continue;
        for (uint32_t k = 0; k < in.locations; ++k) {
            const uint32_t a = in.location + k;
            if (a >= kMaxAttribs || !(regs[REG_ATTRIB_ENABLE_MASK] & (1u << a))) continue;
            const uint64_t addr = uint64_t(regs[attrib_reg(a, ATTRIB_ADDR_LO)]) |
                                  uint64_t(regs[attrib_reg(a, ATTRIB_ADDR_HI)]) << 32;
            const uint32_t fmt = regs[attrib_reg(a, ATTRIB_FORMAT)];
            const uint32_t bytes = gcs::gl_type_bytes(fmt & 0xffff) * ((fmt >> 16) & 7);
            const uint32_t stride = regs[attrib_reg(a, ATTRIB_STRIDE)];
            const uint32_t divisor = regs[attrib_reg(a, ATTRIB_DIVISOR)];
            for (const auto& [index, id] : b.lanes)
                out.emplace_back(addr + uint64_t(divisor ? b.instance / divisor : index) * stride,
                                 bytes);
        }
    }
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

// ---- the draw ---------------------------------------------------------------

DrawRun::DrawRun(FunctionalGpu& g, const DrawPkt& d) : g_(g), pkt_(d) {
    const RegisterFile& regs = g_.regs_;
    rec_.call_no = d.call_no;
    rec_.frame = g_.frame_index_;
    rec_.program = regs[REG_PROGRAM];
    rec_.mode = d.mode;
    rec_.count = d.count;
    rec_.instances = d.instances;
    Counters& c = rec_.counters;

    auto pit = g_.programs_.find(regs[REG_PROGRAM]);
    if (pit == g_.programs_.end())
        fail("draw at call {}: program {} was never defined", d.call_no, regs[REG_PROGRAM]);
    const shader::NativeProgram& np = *pit->second;
    vs_ = np.stage(shader::Stage::Vertex);
    fs_ = np.stage(shader::Stage::Fragment);
    tcs_ = np.stage(shader::Stage::TessControl);
    tes_ = np.stage(shader::Stage::TessEval);
    if (!vs_ || !fs_)
        fail("draw at call {}: program {} lacks a vertex or fragment shader", d.call_no,
             regs[REG_PROGRAM]);
    if (!tcs_ != !tes_)
        fail("draw at call {}: program {} has only one of the two tessellation shaders", d.call_no,
             regs[REG_PROGRAM]);
    if ((d.mode == GL_PATCHES) != (tcs_ != nullptr))
        fail(
            "draw at call {}: {} (GL 4.6 §10.1.15: patches are drawn by programs with tessellation "
            "shaders, and "
            "only patches)",
            d.call_no,
            d.mode == GL_PATCHES ? "GL_PATCHES without tessellation shaders"
                                 : "a program with tessellation shaders drawing other primitives");
    last_geometry_ = tes_ ? tes_ : vs_;

    for (isa::Warp* w : {&vwarp_, &fwarp_, &cwarp_, &ewarp_}) {
        load_uniforms(*w);
        w->sampler = &g_.tex_;
    }
    vwarp_.prepare(*vs_, g_.cfg_.warp_width);
    fwarp_.prepare(*fs_, g_.cfg_.warp_width);
    if (tcs_) {
        cwarp_.prepare(*tcs_, g_.cfg_.warp_width);
        ewarp_.prepare(*tes_, g_.cfg_.warp_width);
        patch_vertices_ = regs[REG_PATCH_VERTICES];
        if (patch_vertices_ == 0 || patch_vertices_ > isa::kPatchMaxVertices)
            fail("draw at call {}: {} vertices per patch (1 to {})", d.call_no, patch_vertices_,
                 isa::kPatchMaxVertices);
        if (tcs_->tess_output_vertices > g_.cfg_.warp_width)
            fail("draw at call {}: an output patch of {} vertices does not fit a warp of {} lanes",
                 d.call_no, tcs_->tess_output_vertices, g_.cfg_.warp_width);
        patches_per_warp_ = g_.cfg_.warp_width / tcs_->tess_output_vertices;
        tess_.domain = tes_->tess_domain == isa::TessDomain::Quads      ? TessDomain::Quads
                       : tes_->tess_domain == isa::TessDomain::Isolines ? TessDomain::Isolines
                                                                        : TessDomain::Triangles;
        tess_.spacing =
            tes_->tess_spacing == isa::TessSpacing::FractionalOdd    ? TessSpacing::FractionalOdd
            : tes_->tess_spacing == isa::TessSpacing::FractionalEven ? TessSpacing::FractionalEven
                                                                     : TessSpacing::Equal;
        tess_.cw = tes_->tess_cw;
        tess_.point_mode = tes_->tess_point_mode;
    }

    RopState rs = RopState::from(regs, g_.targets_);
    rs.more_color = g_.more_targets_.color;
    g_.rop_.set_state(rs);
    g_.rop_.reset_counters();
    g_.tex_.reset_counters();
    g_.clipper_.reset_stats();
    g_.raster_.reset_stats();
    g_.prims_.clear();
    tests_ = g_.rop_.tests_enabled();

    // The rasterizer's bounds: the viewport (which clipping would have cut
    // to), the scissor box and the render target.
    vp_ = Viewport{float(int32_t(regs[REG_VIEWPORT_X])), float(int32_t(regs[REG_VIEWPORT_Y])),
                   float(int32_t(regs[REG_VIEWPORT_W])), float(int32_t(regs[REG_VIEWPORT_H])),
                   bits_f32(regs[REG_DEPTH_NEAR]),       bits_f32(regs[REG_DEPTH_FAR]),
                   regs[REG_CLIP_DEPTH_ZERO_TO_ONE] != 0};
    Rect bounds{int32_t(regs[REG_VIEWPORT_X]), int32_t(regs[REG_VIEWPORT_Y]),
                int32_t(regs[REG_VIEWPORT_X]) + int32_t(regs[REG_VIEWPORT_W]),
                int32_t(regs[REG_VIEWPORT_Y]) + int32_t(regs[REG_VIEWPORT_H])};
    const RenderTargetsPkt& t = g_.targets_;
    const SurfaceDesc& any = t.color.valid() ? t.color : t.depth.valid() ? t.depth : t.stencil;
    bounds.x0 = std::max(bounds.x0, 0);
    bounds.y0 = std::max(bounds.y0, 0);
    bounds.x1 = std::min(bounds.x1, int32_t(any.width));
    bounds.y1 = std::min(bounds.y1, int32_t(any.height));
    if (rs.scissor) {
        bounds.x0 = std::max(bounds.x0, rs.sc_x);
        bounds.y0 = std::max(bounds.y0, rs.sc_y);
        bounds.x1 = std::min(bounds.x1, rs.sc_x + rs.sc_w);
        bounds.y1 = std::min(bounds.y1, rs.sc_y + rs.sc_h);
    }
    g_.raster_.set_bounds(bounds);
    samples_ = any.samples;
    grid_ = any.grid();
    g_.raster_.set_samples(samples_);
    early_z_ = FunctionalGpu::use_early_z(*fs_, regs);
    rec_.early_z = early_z_;
    cull_ = regs[REG_CULL_ENABLE] ? regs[REG_CULL_FACE] : 0;
    ccw_front_ = regs[REG_FRONT_FACE] == GL_CCW;
    poly_offset_ = regs[REG_POLY_OFFSET_ENABLE] != 0;
    discard_all_ = regs[REG_RASTERIZER_DISCARD] != 0;
    line_width_ = bits_f32(regs[REG_LINE_WIDTH]);
    po_factor_ = bits_f32(regs[REG_POLY_OFFSET_FACTOR]);
    po_units_ = bits_f32(regs[REG_POLY_OFFSET_UNITS]);
    depth_r_ = t.depth.valid() ? depth_resolution(t.depth.format) : 0.0f;

    // Indices.
    std::vector<uint32_t> indices(d.count);
    if (d.index_size) {
        const uint8_t* ib = g_.mem_.at(d.index_address, uint64_t(d.count) * d.index_size);
        for (uint32_t i = 0; i < d.count; ++i) {
            if (d.index_size == 1)
                indices[i] = ib[i];
            else if (d.index_size == 2)
                indices[i] = uint32_t(ib[2 * i]) | uint32_t(ib[2 * i + 1]) << 8;
            else
                std::memcpy(&indices[i], ib + 4 * i, 4);
        }
    } else {
        for (uint32_t i = 0; i < d.count; ++i) indices[i] = d.first + i;
    }
    const uint32_t restart = d.index_size == 1 ? 0xffu : d.index_size == 2 ? 0xffffu : 0xffffffffu;
    const bool use_restart = d.index_size && regs[REG_PRIMITIVE_RESTART];

    uint32_t slots = 0;
    for (const auto& o : last_geometry_->outputs)
        if (o.builtin == isa::Builtin::None)
            slots = std::max(slots, (o.location + o.locations) * 4);
    g_.vstore_.reset(slots);

    // Vertex fetch with a FIFO post-transform cache: each miss is a vertex
    // to shade, batched by warp; each primitive refers to vertex ids.
    const uint32_t W = g_.cfg_.warp_width;
    for (uint32_t inst = 0; inst < d.instances; ++inst) {
        std::vector<uint32_t> refs(d.count, UINT32_MAX);
        std::deque<std::pair<uint32_t, uint32_t>> fifo;
        std::unordered_map<uint32_t, uint32_t> in_fifo;
        VertexBatch batch;
        batch.instance = inst;
        for (uint32_t i = 0; i < d.count; ++i) {
            const uint32_t idx = indices[i];
            if (use_restart && idx == restart) continue;
            auto hit = in_fifo.find(idx);
            if (hit != in_fifo.end()) {
                refs[i] = hit->second;
                ++c.vs_cache_hits;
                continue;
            }
            // Tessellated draws keep vertex shader outputs for the control
            // shader; the vertex store gets the evaluation shader's.
            const uint32_t id = tcs_ ? vs_count_++ : g_.vstore_.add();
            refs[i] = id;
            batch.lanes.emplace_back(idx, id);
            batch.max_id = id;
            if (g_.cfg_.vertex_cache) {
                fifo.emplace_back(idx, id);
                in_fifo[idx] = id;
                if (fifo.size() > g_.cfg_.vertex_cache) {
                    in_fifo.erase(fifo.front().first);
                    fifo.pop_front();
                }
            }
            if (batch.lanes.size() == W) {
                batches_.push_back(std::move(batch));
                batch = VertexBatch{};
                batch.instance = inst;
            }
        }
        if (!batch.lanes.empty()) batches_.push_back(std::move(batch));
        // Primitive assembly, split at restart indices.
        const size_t before = tcs_ ? patches_.size() : prims_in_.size();
        if (tcs_) {
            // Patches of patch_vertices_ vertices; a partial one at the end is
            // ignored (GL 4.6 §10.1.15).
            for (uint32_t pnum = 0; (pnum + 1) * patch_vertices_ <= d.count; ++pnum) {
                Patch pt;
                pt.first = uint32_t(patch_refs_.size());
                pt.primitive_id = pnum;
                bool complete = true;
                for (uint32_t k = 0; k < patch_vertices_; ++k) {
                    const uint32_t r = refs[pnum * patch_vertices_ + k];
                    complete = complete && r != UINT32_MAX;
                    patch_refs_.push_back(r);
                    pt.max_id = std::max(pt.max_id, r);
                }
                if (!complete) {
                    patch_refs_.resize(pt.first);
                    continue;
                }
                patches_.push_back(pt);
            }
            c.ia_primitives += patches_.size() - before;
            continue;
        }
        uint32_t start = 0;
        for (uint32_t i = 0; i <= d.count; ++i) {
            if (i == d.count || refs[i] == UINT32_MAX) {
                if (i > start) assemble(d.mode, refs.data() + start, i - start, prims_in_);
                start = i + 1;
            }
        }
        c.ia_primitives += prims_in_.size() - before;
    }
    c.ia_vertices = uint64_t(d.count) * d.instances;
    if (tcs_) {
        vs_out_.assign(size_t(vs_count_) * isa::kPatchVertexDwords, 0);
        control_warps_ = (patches_.size() + patches_per_warp_ - 1) / patches_per_warp_;
        patch_out_.resize(patches_.size());
    }
    if (discard_all_) prims_in_.clear();
}

// A warp about to run `lanes` lanes of a geometry stage (or quads' pixels).
void DrawRun::begin_warp(isa::Warp& w, size_t lanes, bool quads, isa::WarpTrace* trace) {
    w.lanes = lanes >= 64 ? ~0ull : (1ull << lanes) - 1;
    w.helpers = 0;
    w.quads = quads;
    w.killed = 0;
    w.stats = {};
    w.trace = trace;
    g_.tex_.set_trace(trace);
}

void DrawRun::load_uniforms(isa::Warp& w) const {
    const RegisterFile& regs = g_.regs_;
    const uint64_t uaddr = uint64_t(regs[REG_UNIFORM_ADDR_LO]) | uint64_t(regs[REG_UNIFORM_ADDR_HI])
                                                                     << 32;
    const uint32_t ubytes = regs[REG_UNIFORM_SIZE];
    w.uniforms = ubytes ? g_.mem_.at(uaddr, ubytes) : nullptr;
    w.uniform_bytes = ubytes;
    for (uint32_t b = 0; b < kMaxUniformBlocks && b < w.blocks.size(); ++b) {
        const uint64_t a =
            uint64_t(regs[ubo_reg(b, UBO_ADDR_LO)]) | uint64_t(regs[ubo_reg(b, UBO_ADDR_HI)]) << 32;
        const uint32_t n = regs[ubo_reg(b, UBO_SIZE)];
        const bool ok = n && g_.mem_.contains(a, n);
        w.blocks[b] = ok ? g_.mem_.at(a, n) : nullptr;
        w.block_bytes[b] = ok ? n : 0;
    }
}

void DrawRun::store_outputs(const isa::Program& p, const isa::Warp& w,
                            const std::vector<std::pair<uint32_t, uint32_t>>& lanes) {
    VertexStore& store = g_.vstore_;
    for (const auto& out : p.outputs) {
        for (size_t l = 0; l < lanes.size(); ++l) {
            const uint32_t id = lanes[l].second;
            if (out.builtin == isa::Builtin::Position) {
                float* clip = store.clip(id);
                for (int k = 0; k < 4; ++k)
                    clip[k] = std::bit_cast<float>(w.reg(out.regs[size_t(k)])[l]);
            } else if (out.builtin == isa::Builtin::PointSize) {
                store.point_size(id) = std::bit_cast<float>(w.reg(out.regs[0])[l]);
            } else if (out.builtin == isa::Builtin::None) {
                float* attr = store.attr(id);
                for (uint32_t k = 0; k < out.locations; ++k)
                    for (uint32_t comp = 0; comp < out.components; ++comp)
                        attr[(out.location + k) * 4 + comp] =
                            std::bit_cast<float>(w.reg(out.regs[k * out.components + comp])[l]);
            }
        }
    }
}

uint32_t DrawRun::control_warp_needs(size_t w) const {
    uint32_t m = 0;
    const size_t first = w * patches_per_warp_,
                 last = std::min(patches_.size(), first + patches_per_warp_);
    for (size_t p = first; p < last; ++p) m = std::max(m, patches_[p].max_id);
    return m;
}

void DrawRun::shade_control(size_t wi, isa::WarpTrace* trace) {
    const isa::Program& tcs = *tcs_;
    const uint32_t ov = tcs.tess_output_vertices;
    const size_t first = wi * patches_per_warp_,
                 last = std::min(patches_.size(), first + patches_per_warp_);
    const size_t n = last - first;
    Counters& c = rec_.counters;
    isa::Warp& w = cwarp_;
    const size_t lanes = n * ov;
    begin_warp(w, lanes, false, trace);
    // Each patch's input: its vertices' vertex shader outputs.
    control_in_.assign(n * isa::kPatchDwords, 0);
    w.patch_in.fill(nullptr);
    w.patch_out.fill(nullptr);
    for (size_t j = 0; j < n; ++j) {
        const Patch& pt = patches_[first + j];
        uint32_t* in = control_in_.data() + j * isa::kPatchDwords;
        for (uint32_t k = 0; k < patch_vertices_; ++k)
            std::copy_n(
                vs_out_.data() + size_t(patch_refs_[pt.first + k]) * isa::kPatchVertexDwords,
                isa::kPatchVertexDwords, in + size_t(k) * isa::kPatchVertexDwords);
        patch_out_[first + j].assign(isa::kPatchDwords, 0);
        for (uint32_t k = 0; k < ov; ++k) {
            w.patch_in[j * ov + k] = in;
            w.patch_out[j * ov + k] = patch_out_[first + j].data();
        }
    }
    for (const auto& in : tcs.inputs) {
        uint32_t* r = w.reg(in.regs.at(0));
        for (size_t l = 0; l < lanes; ++l) {
            const Patch& pt = patches_[first + l / ov];
            switch (in.builtin) {
                case isa::Builtin::InvocationId:
                    r[l] = uint32_t(l % ov);
                    break;
                case isa::Builtin::PrimitiveId:
                    r[l] = pt.primitive_id;
                    break;
                case isa::Builtin::PatchVertices:
                    r[l] = patch_vertices_;
                    break;
                default:
                    fail("{}: input {} is not available to a tessellation control shader", tcs.name,
                         in.name);
            }
        }
    }
    isa::run(tcs, w);
    w.trace = nullptr;
    g_.tex_.set_trace(nullptr);
    ++c.tcs_warps;
    c.tcs_invocations += lanes;
    c.tcs_instructions += w.stats.warp_instructions.total();
}

DrawRun::TessWork DrawRun::tessellate(size_t pi) {
    Counters& c = rec_.counters;
    const std::vector<uint32_t>& out = patch_out_.at(pi);
    if (out.empty()) fail("internal error: patch {} tessellated before its control shader ran", pi);
    TessParams tp = tess_;
    for (int k = 0; k < 4; ++k)
        tp.outer[k] = std::bit_cast<float>(out[isa::kPatchTessOuterSlot + uint32_t(k)]);
    for (int k = 0; k < 2; ++k)
        tp.inner[k] = std::bit_cast<float>(out[isa::kPatchTessInnerSlot + uint32_t(k)]);
    const TessOutput t = func::tessellate(tp);
    TessWork r;
    ++c.ts_patches;
    if (t.discarded) {
        ++c.ts_discarded;
        r.discarded = true;
        return r;
    }
    const uint32_t W = g_.cfg_.warp_width;
    std::vector<uint32_t> ids(t.coords.size());
    for (size_t k = 0; k < t.coords.size(); ++k) {
        ids[k] = g_.vstore_.add();
        // Clipping adds vertices to the store too (the timing model clips
        // while patches are still being tessellated), so ids have gaps.
        if (domain_coord_.size() <= ids[k]) domain_coord_.resize(size_t(ids[k]) + 1);
        domain_coord_[ids[k]] = t.coords[k];
        open_domain_.lanes.emplace_back(uint32_t(pi), ids[k]);
        open_domain_.max_id = ids[k];
        if (open_domain_.lanes.size() == W) {
            domain_batches_.push_back(std::move(open_domain_));
            open_domain_ = VertexBatch{};
            ++r.batches_closed;
        }
    }
    const uint32_t per = t.prim == TessOutput::Prim::Points  ? 1
                         : t.prim == TessOutput::Prim::Lines ? 2
                                                             : 3;
    for (size_t k = 0; k + per <= t.indices.size(); k += per) {
        Primitive p{};
        p.count = uint8_t(per);
        for (uint32_t j = 0; j < per; ++j) p.v[j] = ids[t.indices[k + j]];
        p.provoking = p.v[per - 1];
        if (!discard_all_) prims_in_.push_back(p);
    }
    r.points = uint32_t(t.coords.size());
    r.primitives = uint32_t(t.primitives());
    c.ts_domain_points += r.points;
    c.ts_primitives += r.primitives;
    return r;
}

bool DrawRun::close_domain_batch() {
    if (open_domain_.lanes.empty()) return false;
    domain_batches_.push_back(std::move(open_domain_));
    open_domain_ = VertexBatch{};
    return true;
}

void DrawRun::shade_evaluation(size_t bi, isa::WarpTrace* trace) {
    const VertexBatch& batch = domain_batches_.at(bi);
    const isa::Program& tes = *tes_;
    const uint32_t W = g_.cfg_.warp_width;
    Counters& c = rec_.counters;
    isa::Warp& w = ewarp_;
    begin_warp(w, batch.lanes.size(), false, trace);
    w.patch_in.fill(nullptr);
    w.patch_out.fill(nullptr);
    for (size_t l = 0; l < batch.lanes.size(); ++l)
        w.patch_in[l] = patch_out_.at(batch.lanes[l].first).data();
    for (const auto& in : tes.inputs) {
        for (size_t l = 0; l < batch.lanes.size(); ++l) {
            const auto [patch, id] = batch.lanes[l];
            switch (in.builtin) {
                case isa::Builtin::TessCoord: {
                    const TessCoord& tc = domain_coord_.at(id);
                    const float uvw[3] = {tc.u, tc.v, tc.w};
                    for (size_t k = 0; k < in.regs.size() && k < 3; ++k)
                        w.reg(in.regs[k])[l] = std::bit_cast<uint32_t>(uvw[k]);
                    break;
                }
                case isa::Builtin::PrimitiveId:
                    w.reg(in.regs.at(0))[l] = patches_[patch].primitive_id;
                    break;
                case isa::Builtin::PatchVertices:
                    w.reg(in.regs.at(0))[l] = tcs_->tess_output_vertices;
                    break;
                default:
                    fail("{}: input {} is not available to a tessellation evaluation shader",
                         tes.name, in.name);
            }
        }
    }
    for (const auto& out : tes.outputs)
        for (uint16_t r : out.regs) std::fill_n(w.reg(r), W, 0u);
    isa::run(tes, w);
    w.trace = nullptr;
    g_.tex_.set_trace(nullptr);
    ++c.tes_warps;
    c.tes_invocations += batch.lanes.size();
    c.tes_instructions += w.stats.warp_instructions.total();
    store_outputs(tes, w, batch.lanes);
}

DrawRun::~DrawRun() {
    g_.tex_.set_trace(nullptr);
}

uint32_t DrawRun::warp_width() const {
    return g_.cfg_.warp_width;
}
const gcs::SurfaceDesc& DrawRun::color_target(uint32_t t) const {
    return t == 0 ? g_.targets_.color : g_.more_targets_.color.at(t - 1);
}
const RenderTargetsPkt& DrawRun::targets() const {
    return g_.targets_;
}

void DrawRun::shade_vertices(size_t bi, isa::WarpTrace* trace) {
    const VertexBatch& batch = batches_.at(bi);
    const isa::Program& vs = *vs_;
    const uint32_t W = g_.cfg_.warp_width;
    Counters& c = rec_.counters;
    isa::Warp& w = vwarp_;
    begin_warp(w, batch.lanes.size(), false, trace);
    for (const auto& in : vs.inputs) {
        if (in.builtin == isa::Builtin::VertexIndex || in.builtin == isa::Builtin::InstanceIndex) {
            uint32_t* r = w.reg(in.regs.at(0));
            for (size_t l = 0; l < batch.lanes.size(); ++l)
                r[l] =
                    in.builtin == isa::Builtin::VertexIndex ? batch.lanes[l].first : batch.instance;
            continue;
        }
        if (in.builtin != isa::Builtin::None) continue;
        for (uint32_t k = 0; k < in.locations; ++k) {
            for (size_t l = 0; l < batch.lanes.size(); ++l) {
                uint32_t v[4];
                fetch_attribute(in.location + k, batch.lanes[l].first, batch.instance, v,
                                in.is_integer);
                for (uint32_t comp = 0; comp < in.components; ++comp)
                    w.reg(in.regs[k * in.components + comp])[l] = v[comp];
            }
        }
    }
    for (const auto& out : vs.outputs)
        for (uint16_t r : out.regs) std::fill_n(w.reg(r), W, 0u);
    isa::run(vs, w);
    w.trace = nullptr;
    g_.tex_.set_trace(nullptr);
    ++c.vs_warps;
    c.vs_invocations += batch.lanes.size();
    g_.account_shader(w.stats, true, c);
    if (!tcs_) {
        store_outputs(vs, w, batch.lanes);
        return;
    }
    // For the control shader: patch-memory layout (isa.hpp).
    for (const auto& out : vs.outputs) {
        for (size_t l = 0; l < batch.lanes.size(); ++l) {
            uint32_t* row =
                vs_out_.data() + size_t(batch.lanes[l].second) * isa::kPatchVertexDwords;
            if (out.builtin == isa::Builtin::Position) {
                for (int k = 0; k < 4; ++k)
                    row[isa::kPatchPositionSlot + uint32_t(k)] = w.reg(out.regs[size_t(k)])[l];
            } else if (out.builtin == isa::Builtin::PointSize) {
                row[isa::kPatchPointSizeSlot] = w.reg(out.regs[0])[l];
            } else if (out.builtin == isa::Builtin::None) {
                for (uint32_t k = 0; k < out.locations; ++k)
                    for (uint32_t comp = 0; comp < out.components; ++comp) {
                        const uint32_t slot = (out.location + k) * 4 + comp;
                        if (slot < isa::kPatchUserLocations * 4)
                            row[slot] = w.reg(out.regs[k * out.components + comp])[l];
                    }
            }
        }
    }
}

uint32_t DrawRun::primitive_needs(size_t k) const {
    const Primitive& p = prims_in_.at(k);
    uint32_t m = p.v[0];
    for (uint32_t i = 1; i < p.count; ++i) m = std::max(m, p.v[i]);
    return m;
}

size_t DrawRun::primitive(size_t k) {
    const Primitive& p = prims_in_.at(k);
    Counters& c = rec_.counters;
    ++c.c_invocations;
    std::vector<Quad> fresh;
    const size_t prims_before = g_.prims_.size();
    if (p.count == 3) {
        tris_.clear();
        bool front = true;
        g_.clipper_.triangle(g_.vstore_, p, vp_, ccw_front_, cull_, tris_, front);
        c.c_primitives += tris_.size();
        for (const auto& t : tris_) g_.raster_.triangle(t, front, p.provoking, g_.prims_, fresh);
    } else if (p.count == 2) {
        WindowVertex w[2];
        if (g_.clipper_.line(g_.vstore_, p, vp_, w)) {
            ++c.c_primitives;
            g_.raster_.line(w[0], w[1], line_width_, p.provoking, g_.prims_, fresh);
        }
    } else {
        WindowVertex w;
        if (g_.clipper_.point(g_.vstore_, p, vp_, w)) {
            ++c.c_primitives;
            const float size = last_geometry_->output(isa::Builtin::PointSize)
                                   ? g_.vstore_.point_size(p.v[0])
                                   : 1.0f;
            g_.raster_.point(w, size, g_.prims_, fresh);
        }
    }
    (void)prims_before;
    // Polygon offset, hierarchical Z and the early tests, in order.
    early_pixels_.clear();
    size_t added = 0;
    for (Quad q : fresh) {
        const RasterPrim& rp = g_.prims_[q.prim];
        if (poly_offset_ && !rp.is_point) {
            const float off = po_factor_ * std::max(std::fabs(rp.dzdx), std::fabs(rp.dzdy)) +
                              po_units_ * depth_r_;
            for (float& z : q.z) z = std::clamp(z + off, 0.0f, 1.0f);
        }
        if (tests_ && !fs_->writes_depth) {
            float zmin = 1.0f, zmax = 0.0f;
            for (uint32_t k = 0; k < 4; ++k)
                for (uint32_t s = 0; s < samples_; ++s)
                    if (q.smask[k] >> s & 1) {
                        const float z = samples_ == 1 ? q.z[k] : sample_z(q, k, s);
                        zmin = std::min(zmin, z);
                        zmax = std::max(zmax, z);
                    }
            // The hierarchical Z's tiles are 8x8 sample slots.
            if (!g_.rop_.hiz_may_pass(q.x * int32_t(grid_.x), q.y * int32_t(grid_.y), zmin, zmax))
                continue;
        }
        if (early_z_ && tests_) {
            for (uint32_t k = 0; k < 4; ++k) {
                if (!(q.cover & (1u << k))) continue;
                const int32_t x = q.x + int32_t(k & 1), y = q.y + int32_t(k >> 1);
                for (uint32_t s = 0; s < samples_; ++s) {
                    if (!(q.smask[k] >> s & 1)) continue;
                    const auto [sx, sy] = grid_.slot(x, y, s);
                    ++c.early_z_tests;
                    early_pixels_.emplace_back(sx, sy);
                    if (!g_.rop_.depth_stencil(sx, sy, samples_ == 1 ? q.z[k] : sample_z(q, k, s),
                                               rp.front)) {
                        q.smask[k] &= uint8_t(~(1u << s));
                        ++c.early_z_kills;
                    }
                }
                if (!q.smask[k]) q.cover &= uint8_t(~(1u << k));
            }
            if (!q.cover) continue;
        }
        ready_.push_back(q);
        ++added;
    }
    quads_total_ += added;
    return added;
}

const RasterStats& DrawRun::raster_stats() const {
    return g_.raster_.stats();
}
const RopCounters& DrawRun::rop_counters() const {
    return g_.rop_.counters();
}
const ClipStats& DrawRun::clip_stats() const {
    return g_.clipper_.stats();
}

bool DrawRun::next_fragment_warp(FragmentWarp& w, bool flush, size_t quads_allowed) {
    const size_t per_warp = g_.cfg_.warp_width / 4;
    const size_t allowed = quads_allowed > quads_taken_ ? quads_allowed - quads_taken_ : 0;
    const size_t avail = std::min(ready_.size() - ready_at_, allowed);
    if (avail == 0 || (!flush && avail < per_warp)) return false;
    const size_t n = std::min(avail, per_warp);
    w.sequence = next_sequence_++;
    w.quads.assign(ready_.begin() + long(ready_at_), ready_.begin() + long(ready_at_ + n));
    w.shaded = false;
    ready_at_ += n;
    quads_taken_ += n;
    if (ready_at_ == ready_.size()) {
        ready_.clear();
        ready_at_ = 0;
    }
    return true;
}

namespace {

class FragmentInterpolator final : public isa::Interpolator {
  public:
    const float* a0[isa::kMaxWarpWidth];
    const float* a1[isa::kMaxWarpWidth];
    const float* a2[isa::kMaxWarpWidth];
    const float* prov[isa::kMaxWarpWidth];
    // [0]: at the pixel centre; [1]: at the centroid location (the same
    // unless the pixel is a partly covered multisample one).
    float p0[2][isa::kMaxWarpWidth], p1[2][isa::kMaxWarpWidth],
        p2[2][isa::kMaxWarpWidth];  // perspective-correct
    float l0[2][isa::kMaxWarpWidth], l1[2][isa::kMaxWarpWidth],
        l2[2][isa::kMaxWarpWidth];  // screen-space

    void interpolate(uint32_t slot, uint8_t mode, uint64_t mask, float* out) override {
        const size_t at = mode & isa::kInterpCentroid ? 1 : 0;
        for (uint32_t l = 0; mask; ++l, mask >>= 1) {
            if (!(mask & 1)) continue;
            if (mode & isa::kInterpFlat)
                out[l] = prov[l][slot];
            else if (mode & isa::kInterpLinear)
                out[l] =
                    l0[at][l] * a0[l][slot] + l1[at][l] * a1[l][slot] + l2[at][l] * a2[l][slot];
            else
                out[l] =
                    p0[at][l] * a0[l][slot] + p1[at][l] * a1[l][slot] + p2[at][l] * a2[l][slot];
        }
    }
};

}  // namespace

void DrawRun::shade_fragments(FragmentWarp& fw, isa::WarpTrace* trace) {
    const isa::Program& fs = *fs_;
    const uint32_t W = g_.cfg_.warp_width;
    Counters& c = rec_.counters;
    const isa::IoVar* frag_coord = fs.input(isa::Builtin::FragCoord);
    const isa::IoVar* front_facing = fs.input(isa::Builtin::FrontFacing);
    const isa::IoVar* point_coord = fs.input(isa::Builtin::PointCoord);
    const isa::IoVar* helper = fs.input(isa::Builtin::HelperInvocation);
    const isa::IoVar* depth_out = fs.output(isa::Builtin::FragDepth);
    const isa::IoVar* color_out = nullptr;
    std::array<const isa::IoVar*, kMaxColorTargets> target_out{};
    for (const auto& o : fs.outputs)
        if (o.builtin == isa::Builtin::None)
            for (uint32_t k = 0; k < o.locations; ++k)
                if (o.location + k < kMaxColorTargets) target_out[o.location + k] = &o;
    color_out = target_out[0];

    bool centroid = false;  // an input interpolated at the centroid
    for (const auto& in : fs.inputs) centroid |= (in.interp & isa::kInterpCentroid) != 0;
    FragmentInterpolator interp;
    isa::Warp& w = fwarp_;
    w.interp = &interp;
    const size_t n = fw.quads.size();
    begin_warp(w, n * 4, true, trace);
    const VertexStore& store = g_.vstore_;
    for (size_t k = 0; k < n; ++k) {
        const Quad& q = fw.quads[k];
        const RasterPrim& p = g_.prims_[q.prim];
        for (uint32_t px = 0; px < 4; ++px) {
            const uint32_t l = uint32_t(k) * 4 + px;
            if (!(q.cover & (1u << px))) w.helpers |= 1ull << l;
            interp.a0[l] = store.attr(p.id[0]);
            interp.a1[l] = store.attr(p.id[1]);
            interp.a2[l] = store.attr(p.id[2]);
            interp.prov[l] = store.attr(p.provoking);
            // Centroid (ES 3.2 §14.3.1.1): a location inside the pixel and the
            // primitive; the centre, unless a multisample pixel is partly
            // covered: then its first covered sample. The barycentrics are
            // linear in screen space, so the quad's own pixels give their slopes.
            const uint32_t full = (1u << samples_) - 1;
            float ox = 0, oy = 0;
            if (samples_ > 1 && q.smask[px] && q.smask[px] != full) {
                const auto pos =
                    gcs::sample_position(samples_, uint32_t(std::countr_zero(q.smask[px])));
                ox = float(pos[0]) / 16.0f - 0.5f;
                oy = float(pos[1]) / 16.0f - 0.5f;
            }
            float inv_sum = 0;
            for (size_t at = 0; at < (centroid ? 2u : 1u); ++at) {
                float b1 = q.l1[px], b2 = q.l2[px];
                if (at && (ox != 0 || oy != 0)) {
                    b1 += ox * (q.l1[1] - q.l1[0]) + oy * (q.l1[2] - q.l1[0]);
                    b2 += ox * (q.l2[1] - q.l2[0]) + oy * (q.l2[2] - q.l2[0]);
                }
                const float b0 = 1.0f - b1 - b2;
                interp.l0[at][l] = b0;
                interp.l1[at][l] = b1;
                interp.l2[at][l] = b2;
                const float w0 = b0 * p.inv_w[0], w1 = b1 * p.inv_w[1], w2 = b2 * p.inv_w[2];
                const float sum = w0 + w1 + w2;
                if (!at) inv_sum = sum;
                const float s = 1.0f / sum;
                interp.p0[at][l] = w0 * s;
                interp.p1[at][l] = w1 * s;
                interp.p2[at][l] = w2 * s;
            }
            const float fx = float(q.x + int32_t(px & 1)) + 0.5f,
                        fy = float(q.y + int32_t(px >> 1)) + 0.5f;
            if (frag_coord) {
                w.freg(frag_coord->regs[0])[l] = fx;
                w.freg(frag_coord->regs[1])[l] = fy;
                w.freg(frag_coord->regs[2])[l] = q.z[px];
                w.freg(frag_coord->regs[3])[l] = inv_sum;
            }
            if (front_facing) w.reg(front_facing->regs[0])[l] = p.front ? ~0u : 0u;
            if (helper) w.reg(helper->regs[0])[l] = (q.cover & (1u << px)) ? 0u : ~0u;
            if (point_coord && point_coord->regs.size() >= 2) {
                // ES 3.2 §14.4: s = 1/2 + (x_f + 1/2 - x_w) / size, t = 1/2 - (y_f + 1/2 - y_w) /
                // size.
                w.freg(point_coord->regs[0])[l] = p.is_point ? 0.5f + (fx - p.px) / p.psize : 0.0f;
                w.freg(point_coord->regs[1])[l] = p.is_point ? 0.5f - (fy - p.py) / p.psize : 0.0f;
            }
        }
    }
    for (const auto& o : fs.outputs)
        for (uint16_t reg : o.regs) std::fill_n(w.reg(reg), W, 0u);
    isa::run(fs, w);
    w.trace = nullptr;
    g_.tex_.set_trace(nullptr);
    ++c.ps_warps;
    g_.account_shader(w.stats, false, c);
    fw.color.assign(n, {});
    fw.depth.assign(n, {});
    for (uint32_t t = 1; t < kMaxColorTargets; ++t) {
        auto& mc = fw.more_color[t - 1];
        mc.clear();
        const isa::IoVar* o = target_out[t];
        if (!o || !g_.rop_.has_target(t)) continue;
        // An output array (out vec4 c[3]) has its elements in consecutive registers.
        const uint32_t first = (t - o->location) * o->components;
        mc.assign(n, {});
        for (size_t k = 0; k < n; ++k)
            for (uint32_t px = 0; px < 4; ++px) {
                RGBA col{0, 0, 0, 1};
                for (uint32_t ch = 0; ch < o->components && ch < 4; ++ch)
                    col[ch] =
                        std::bit_cast<float>(w.reg(o->regs[first + ch])[uint32_t(k) * 4 + px]);
                mc[k][px] = col;
            }
    }
    fw.killed = w.killed;
    for (size_t k = 0; k < n; ++k) {
        for (uint32_t px = 0; px < 4; ++px) {
            const uint32_t l = uint32_t(k) * 4 + px;
            RGBA col{0, 0, 0, 1};
            if (color_out)
                for (size_t ch = 0; ch < color_out->regs.size() && ch < 4; ++ch)
                    col[ch] = std::bit_cast<float>(w.reg(color_out->regs[ch])[l]);
            // Covered pixels only (helpers' results are unused).
            if ((fw.quads[k].cover >> px & 1) && (std::isnan(col[0]) || std::isnan(col[1]) ||
                                                  std::isnan(col[2]) || std::isnan(col[3])))
                ++c.ps_nan_colors;
            fw.color[k][px] = col;
            fw.depth[k][px] =
                depth_out
                    ? std::clamp(std::bit_cast<float>(w.reg(depth_out->regs[0])[l]), 0.0f, 1.0f)
                    : fw.quads[k].z[px];
        }
    }
    fw.shaded = true;
}

void DrawRun::rop(const FragmentWarp& fw) {
    Counters& c = rec_.counters;
    rop_pixels_.clear();
    const bool has_color = [&] {
        for (const auto& o : fs_->outputs)
            if (o.builtin == isa::Builtin::None && o.location == 0) return true;
        return false;
    }();
    const bool blend = g_.rop_.state().blend;
    for (size_t k = 0; k < fw.quads.size(); ++k) {
        const Quad& q = fw.quads[k];
        const RasterPrim& p = g_.prims_[q.prim];
        for (uint32_t px = 0; px < 4; ++px) {
            const uint32_t l = uint32_t(k) * 4 + px;
            if (!(q.cover & (1u << px))) {
                ++c.ps_helpers;
                continue;
            }
            ++c.ps_invocations;
            if ((fw.killed >> l) & 1) {
                ++c.ps_discards;
                continue;
            }
            const int32_t x = q.x + int32_t(px & 1), y = q.y + int32_t(px >> 1);
            // Each covered sample (the pixel itself when single-sampled):
            // its own depth and stencil test, then the shaded colour.
            for (uint32_t s = 0; s < samples_; ++s) {
                if (!(q.smask[px] >> s & 1)) continue;
                const auto [sx, sy] = grid_.slot(x, y, s);
                if (!early_z_ && tests_) {
                    ++c.late_z_tests;
                    const float z =
                        samples_ == 1 || fs_->writes_depth ? fw.depth[k][px] : sample_z(q, px, s);
                    if (!g_.rop_.depth_stencil(sx, sy, z, p.front)) continue;
                }
                if (has_color) {
                    g_.rop_.write_color(sx, sy, fw.color[k][px]);
                    rop_pixels_.push_back({sx, sy, blend ? 1 : 0, 0});
                }
                for (uint32_t t = 1; t < kMaxColorTargets; ++t) {
                    if (fw.more_color[t - 1].empty()) continue;
                    g_.rop_.write_color(sx, sy, fw.more_color[t - 1][k][px], t);
                    rop_pixels_.push_back({sx, sy, blend ? 1 : 0, int32_t(t)});
                }
            }
        }
    }
}

float DrawRun::sample_z(const Quad& q, uint32_t p, uint32_t s) const {
    const RasterPrim& rp = g_.prims_[q.prim];
    const auto pos = gcs::sample_position(samples_, s);
    const float ox = float(pos[0]) / 16.0f - 0.5f, oy = float(pos[1]) / 16.0f - 0.5f;
    return std::clamp(q.z[p] + rp.dzdx * ox + rp.dzdy * oy, 0.0f, 1.0f);
}

void DrawRun::finish() {
    Counters& c = rec_.counters;
    const ClipStats& cs = g_.clipper_.stats();
    c.c_clipped = cs.clipped;
    c.c_rejected = cs.rejected;
    c.c_culled = cs.culled;
    const RasterStats& rst = g_.raster_.stats();
    c.rs_triangles = rst.triangles;
    c.rs_tiles = rst.tiles;
    c.rs_quads = rst.quads;
    c.rs_pixels = rst.pixels;
    c.rs_samples = rst.samples;
    const RopCounters& rc = g_.rop_.counters();
    c.hiz_tests = rc.hiz_tests;
    c.hiz_rejects = rc.hiz_rejects;
    c.depth_pass = rc.depth_pass;
    c.depth_fail = rc.depth_fail;
    c.depth_ties = rc.depth_ties;
    c.stencil_pass = rc.stencil_pass;
    c.stencil_fail = rc.stencil_fail;
    c.pixels_written = rc.pixels_written;
    c.pixels_blended = rc.blended;
    const TextureCounters& tc = g_.tex_.counters();
    c.tex_requests = tc.requests;
    c.tex_shadow_compares = tc.shadow_compares;
    c.tex_shadow_passes = tc.shadow_passes;
    c.tex_nearest_lookups = tc.lookups[size_t(FilterMode::Nearest)];
    c.tex_bilinear_lookups = tc.lookups[size_t(FilterMode::Bilinear)];
    c.tex_trilinear_lookups = tc.lookups[size_t(FilterMode::Trilinear)];
    c.tex_anisotropic_lookups = tc.lookups[size_t(FilterMode::Anisotropic)];
    c.tex_nearest_texels = tc.texels[size_t(FilterMode::Nearest)];
    c.tex_bilinear_texels = tc.texels[size_t(FilterMode::Bilinear)];
    c.tex_trilinear_texels = tc.texels[size_t(FilterMode::Trilinear)];
    c.tex_anisotropic_texels = tc.texels[size_t(FilterMode::Anisotropic)];
    c.tex_anisotropic_probes = tc.probes[size_t(FilterMode::Anisotropic)];
    g_.record(std::move(rec_));
}

}  // namespace gpusim::func
