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
    for (const auto& b : p.attrib_bindings) key += "\x03" + b.name + "=" + std::to_string(b.location);
    auto it = cache.find(key);
    if (it != cache.end()) return *it->second;
    std::vector<shader::ShaderSource> srcs;
    for (const auto& s : p.shaders) srcs.push_back({static_cast<shader::Stage>(s.stage), s.source, s.label});
    std::map<std::string, uint32_t> bindings;
    for (const auto& b : p.attrib_bindings) bindings[b.name] = b.location;
    auto linked = shader::link_program(srcs, bindings, static_cast<shader::Dialect>(p.dialect));
    auto np = std::make_unique<shader::NativeProgram>(shader::compile_native(linked, fmt::format("program {}", p.id)));
    return *(cache[key] = std::move(np));
}

FunctionalGpu::FunctionalGpu(const PipelineConfig& cfg, FrameSink* frames)
    : cfg_(cfg), frame_sink_(frames), tex_(mem_), rop_(mem_), clipper_(cfg.guard_band), raster_(cfg.subpixel_bits) {
    if (cfg_.warp_width % 4 || cfg_.warp_width == 0 || cfg_.warp_width > isa::kMaxWarpWidth)
        fail("warp width {} must be a multiple of 4 up to {}", cfg_.warp_width, isa::kMaxWarpWidth);
    if (cfg_.subpixel_bits < 1 || cfg_.subpixel_bits > 12) fail("subpixel bits {} must be from 1 to 12", cfg_.subpixel_bits);
}

FunctionalGpu::~FunctionalGpu() = default;

bool FunctionalGpu::use_early_z(const isa::Program& fs, const RegisterFile& regs) {
    return !fs.discards && !fs.writes_depth && regs[REG_ALPHA_TO_COVERAGE] == 0;
}

void FunctionalGpu::packet(Packet&& pkt) {
    std::visit(
        [&](auto& p) {
            using T = std::decay_t<decltype(p)>;
            if constexpr (std::is_same_v<T, MarkerPkt>) {
            } else if constexpr (std::is_same_v<T, WriteMemPkt>) {
                mem_.write(p.address, p.data.data(), p.data.size());
            } else if constexpr (std::is_same_v<T, WriteSurfacePkt>) {
                write_surface(mem_, p);
                rop_.invalidate(p.dst.address);
            } else if constexpr (std::is_same_v<T, SetRegsPkt>) {
                if (uint64_t(p.first) + p.values.size() > kNumRegs)
                    fail("SET_REGS writes registers {}..{}, past the last ({})", p.first, p.first + p.values.size(), kNumRegs);
                std::copy(p.values.begin(), p.values.end(), regs_.begin() + p.first);
            } else if constexpr (std::is_same_v<T, ProgramPkt>) {
                programs_[p.id] = &ProgramCache::get(p);
            } else if constexpr (std::is_same_v<T, TexturePkt>) {
                tex_.bind(p.slot, p.desc);
            } else if constexpr (std::is_same_v<T, RenderTargetsPkt>) {
                targets_ = p;
            } else if constexpr (std::is_same_v<T, DrawPkt>) {
                draw(p);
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
    rop_.set_state(RopState::from(regs_, targets_));
    rop_.reset_counters();
    rop_.clear(p.mask, p.color, p.depth, p.stencil);
    Counters c;
    c.clears = rop_.counters().clears;
    c.cleared_pixels = rop_.counters().cleared_pixels;
    frame_counters_.add(c);
    totals_.add(c);
}

void FunctionalGpu::present(const PresentPkt& p) {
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
    return std::max(static_cast<float>(v) / static_cast<float>((int64_t(1) << (bits - 1)) - 1), -1.0f);
}

}  // namespace

void FunctionalGpu::fetch_attribute(uint32_t a, uint32_t index, uint32_t instance, uint32_t out[4], bool integer,
                                    Counters& c) {
    const uint32_t one = integer ? 1u : f32_bits(1.0f);
    out[0] = out[1] = out[2] = 0;
    out[3] = one;
    if (!(regs_[REG_ATTRIB_ENABLE_MASK] & (1u << a))) {
        for (int k = 0; k < 4; ++k) out[k] = regs_[attrib_reg(a, AttribReg(ATTRIB_CONST_X + k))];
        return;
    }
    const uint64_t addr = uint64_t(regs_[attrib_reg(a, ATTRIB_ADDR_LO)]) | uint64_t(regs_[attrib_reg(a, ATTRIB_ADDR_HI)]) << 32;
    const uint32_t fmt = regs_[attrib_reg(a, ATTRIB_FORMAT)];
    const uint32_t stride = regs_[attrib_reg(a, ATTRIB_STRIDE)];
    const uint32_t divisor = regs_[attrib_reg(a, ATTRIB_DIVISOR)];
    const uint32_t type = fmt & 0xffff, comps = (fmt >> 16) & 7;
    const bool norm = (fmt >> 19) & 1, int_attr = (fmt >> 20) & 1;
    const uint32_t element = divisor ? instance / divisor : index;
    const uint64_t base = addr + uint64_t(element) * stride;
    ++c.attribute_fetches;
    uint32_t size = 4;
    switch (type) {
        case GL_BYTE:
        case GL_UNSIGNED_BYTE: size = 1; break;
        case GL_SHORT:
        case GL_UNSIGNED_SHORT:
        case GL_HALF_FLOAT:
        case GL_HALF_FLOAT_OES: size = 2; break;
        default: size = 4; break;
    }
    if (!mem_.contains(base, uint64_t(size) * comps)) return;  // reads outside memory see zeros
    const uint8_t* p = mem_.at(base, uint64_t(size) * comps);
    for (uint32_t k = 0; k < comps && k < 4; ++k) {
        const uint8_t* q = p + k * size;
        int64_t iv = 0;
        float fv = 0;
        bool is_int_value = true;
        switch (type) {
            case GL_BYTE: iv = static_cast<int8_t>(q[0]); break;
            case GL_UNSIGNED_BYTE: iv = q[0]; break;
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
            if (norm) fv = sgn ? normalize_signed(iv, bits) : static_cast<float>(double(iv) / double((uint64_t(1) << bits) - 1));
            else fv = static_cast<float>(iv);
        }
        out[k] = f32_bits(fv);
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

void FunctionalGpu::shade_vertices(const isa::Program& vs, const std::vector<std::pair<uint32_t, uint32_t>>& batch,
                                   uint32_t instance, Counters& c) {
    const uint32_t W = cfg_.warp_width;
    isa::Warp& w = warp_;
    w.lanes = batch.size() >= 64 ? ~0ull : (1ull << batch.size()) - 1;
    w.helpers = 0;
    w.quads = false;
    w.killed = 0;
    w.stats = {};
    for (const auto& in : vs.inputs) {
        if (in.builtin == isa::Builtin::VertexIndex || in.builtin == isa::Builtin::InstanceIndex) {
            uint32_t* r = w.reg(in.regs.at(0));
            for (size_t l = 0; l < batch.size(); ++l)
                r[l] = in.builtin == isa::Builtin::VertexIndex ? batch[l].first : instance;
            continue;
        }
        if (in.builtin != isa::Builtin::None) continue;
        for (uint32_t k = 0; k < in.locations; ++k) {
            for (size_t l = 0; l < batch.size(); ++l) {
                uint32_t v[4];
                fetch_attribute(in.location + k, batch[l].first, instance, v, in.is_integer, c);
                for (uint32_t comp = 0; comp < in.components; ++comp) w.reg(in.regs[k * in.components + comp])[l] = v[comp];
            }
        }
    }
    for (const auto& out : vs.outputs)
        for (uint16_t r : out.regs) std::fill_n(w.reg(r), W, 0u);
    isa::run(vs, w);
    ++c.vs_warps;
    c.vs_invocations += batch.size();
    account_shader(w.stats, true, c);
    for (const auto& out : vs.outputs) {
        for (size_t l = 0; l < batch.size(); ++l) {
            const uint32_t id = batch[l].second;
            if (out.builtin == isa::Builtin::Position) {
                float* clip = vstore_.clip(id);
                for (int k = 0; k < 4; ++k) clip[k] = std::bit_cast<float>(w.reg(out.regs[size_t(k)])[l]);
            } else if (out.builtin == isa::Builtin::PointSize) {
                vstore_.point_size(id) = std::bit_cast<float>(w.reg(out.regs[0])[l]);
            } else if (out.builtin == isa::Builtin::None) {
                float* attr = vstore_.attr(id);
                for (uint32_t k = 0; k < out.locations; ++k)
                    for (uint32_t comp = 0; comp < out.components; ++comp)
                        attr[(out.location + k) * 4 + comp] =
                            std::bit_cast<float>(w.reg(out.regs[k * out.components + comp])[l]);
            }
        }
    }
}

// ---- fragments ----------------------------------------------------------

namespace {

class FragmentInterpolator final : public isa::Interpolator {
public:
    const float* a0[isa::kMaxWarpWidth];
    const float* a1[isa::kMaxWarpWidth];
    const float* a2[isa::kMaxWarpWidth];
    const float* prov[isa::kMaxWarpWidth];
    float p0[isa::kMaxWarpWidth], p1[isa::kMaxWarpWidth], p2[isa::kMaxWarpWidth];  // perspective-correct
    float l0[isa::kMaxWarpWidth], l1[isa::kMaxWarpWidth], l2[isa::kMaxWarpWidth];  // screen-space

    void interpolate(uint32_t slot, uint8_t mode, uint64_t mask, float* out) override {
        for (uint32_t l = 0; mask; ++l, mask >>= 1) {
            if (!(mask & 1)) continue;
            if (mode & isa::kInterpFlat) out[l] = prov[l][slot];
            else if (mode & isa::kInterpLinear) out[l] = l0[l] * a0[l][slot] + l1[l] * a1[l][slot] + l2[l] * a2[l][slot];
            else out[l] = p0[l] * a0[l][slot] + p1[l] * a1[l][slot] + p2[l] * a2[l][slot];
        }
    }
};

}  // namespace

void FunctionalGpu::shade_fragments(const isa::Program& fs, bool early_z, bool poly_offset, Counters& c) {
    if (quads_.empty()) return;
    const uint32_t W = cfg_.warp_width, per_warp = W / 4;
    const bool tests = rop_.tests_enabled();
    const float po_factor = bits_f32(regs_[REG_POLY_OFFSET_FACTOR]), po_units = bits_f32(regs_[REG_POLY_OFFSET_UNITS]);
    const float r = targets_.depth.valid() ? depth_resolution(targets_.depth.format) : 0.0f;
    auto offset_of = [&](const RasterPrim& p) {
        if (!poly_offset || p.is_point) return 0.0f;
        return po_factor * std::max(std::fabs(p.dzdx), std::fabs(p.dzdy)) + po_units * r;
    };

    // Hierarchical Z, then early Z, in primitive order.
    size_t kept = 0;
    for (size_t i = 0; i < quads_.size(); ++i) {
        Quad q = quads_[i];
        const RasterPrim& p = prims_[q.prim];
        const float off = offset_of(p);
        if (off != 0.0f)
            for (float& z : q.z) z = std::clamp(z + off, 0.0f, 1.0f);
        if (tests && !fs.writes_depth) {
            float zmin = 1.0f, zmax = 0.0f;
            for (int k = 0; k < 4; ++k)
                if (q.cover & (1u << k)) {
                    zmin = std::min(zmin, q.z[k]);
                    zmax = std::max(zmax, q.z[k]);
                }
            if (!rop_.hiz_may_pass(q.x, q.y, zmin, zmax)) continue;
        }
        if (early_z && tests) {
            for (int k = 0; k < 4; ++k) {
                if (!(q.cover & (1u << k))) continue;
                ++c.early_z_tests;
                if (!rop_.depth_stencil(q.x + (k & 1), q.y + (k >> 1), q.z[k], p.front)) {
                    q.cover &= uint8_t(~(1u << k));
                    ++c.early_z_kills;
                }
            }
            if (!q.cover) continue;
        }
        quads_[kept++] = q;
    }
    quads_.resize(kept);

    const isa::IoVar* frag_coord = fs.input(isa::Builtin::FragCoord);
    const isa::IoVar* front_facing = fs.input(isa::Builtin::FrontFacing);
    const isa::IoVar* point_coord = fs.input(isa::Builtin::PointCoord);
    const isa::IoVar* helper = fs.input(isa::Builtin::HelperInvocation);
    const isa::IoVar* depth_out = fs.output(isa::Builtin::FragDepth);
    const isa::IoVar* color_out = nullptr;
    for (const auto& o : fs.outputs)
        if (o.builtin == isa::Builtin::None && o.location == 0) color_out = &o;

    FragmentInterpolator interp;
    isa::Warp& w = warp_;
    w.interp = &interp;
    w.quads = true;
    for (size_t base = 0; base < quads_.size(); base += per_warp) {
        const size_t n = std::min<size_t>(per_warp, quads_.size() - base);
        w.lanes = n * 4 >= 64 ? ~0ull : (1ull << (n * 4)) - 1;
        w.helpers = 0;
        w.killed = 0;
        w.stats = {};
        for (size_t k = 0; k < n; ++k) {
            const Quad& q = quads_[base + k];
            const RasterPrim& p = prims_[q.prim];
            for (uint32_t px = 0; px < 4; ++px) {
                const uint32_t l = uint32_t(k) * 4 + px;
                if (!(q.cover & (1u << px))) w.helpers |= 1ull << l;
                const float b1 = q.l1[px], b2 = q.l2[px], b0 = 1.0f - b1 - b2;
                interp.a0[l] = vstore_.attr(p.id[0]);
                interp.a1[l] = vstore_.attr(p.id[1]);
                interp.a2[l] = vstore_.attr(p.id[2]);
                interp.prov[l] = vstore_.attr(p.provoking);
                interp.l0[l] = b0;
                interp.l1[l] = b1;
                interp.l2[l] = b2;
                const float w0 = b0 * p.inv_w[0], w1 = b1 * p.inv_w[1], w2 = b2 * p.inv_w[2];
                const float inv_sum = w0 + w1 + w2;
                const float s = 1.0f / inv_sum;
                interp.p0[l] = w0 * s;
                interp.p1[l] = w1 * s;
                interp.p2[l] = w2 * s;
                const float fx = float(q.x + int32_t(px & 1)) + 0.5f, fy = float(q.y + int32_t(px >> 1)) + 0.5f;
                if (frag_coord) {
                    w.freg(frag_coord->regs[0])[l] = fx;
                    w.freg(frag_coord->regs[1])[l] = fy;
                    w.freg(frag_coord->regs[2])[l] = q.z[px];
                    w.freg(frag_coord->regs[3])[l] = inv_sum;
                }
                if (front_facing) w.reg(front_facing->regs[0])[l] = p.front ? ~0u : 0u;
                if (helper) w.reg(helper->regs[0])[l] = (q.cover & (1u << px)) ? 0u : ~0u;
                if (point_coord && point_coord->regs.size() >= 2) {
                    // ES 3.2 §14.4: s = 1/2 + (x_f + 1/2 - x_w) / size, t = 1/2 - (y_f + 1/2 - y_w) / size.
                    w.freg(point_coord->regs[0])[l] = p.is_point ? 0.5f + (fx - p.px) / p.psize : 0.0f;
                    w.freg(point_coord->regs[1])[l] = p.is_point ? 0.5f - (fy - p.py) / p.psize : 0.0f;
                }
            }
        }
        for (const auto& o : fs.outputs)
            for (uint16_t reg : o.regs) std::fill_n(w.reg(reg), W, 0u);
        isa::run(fs, w);
        ++c.ps_warps;
        account_shader(w.stats, false, c);
        for (size_t k = 0; k < n; ++k) {
            const Quad& q = quads_[base + k];
            const RasterPrim& p = prims_[q.prim];
            for (uint32_t px = 0; px < 4; ++px) {
                const uint32_t l = uint32_t(k) * 4 + px;
                if (!(q.cover & (1u << px))) {
                    ++c.ps_helpers;
                    continue;
                }
                ++c.ps_invocations;
                if ((w.killed >> l) & 1) {
                    ++c.ps_discards;
                    continue;
                }
                const int32_t x = q.x + int32_t(px & 1), y = q.y + int32_t(px >> 1);
                if (!early_z && tests) {
                    float z = q.z[px];
                    if (depth_out) z = std::clamp(std::bit_cast<float>(w.reg(depth_out->regs[0])[l]), 0.0f, 1.0f);
                    ++c.late_z_tests;
                    if (!rop_.depth_stencil(x, y, z, p.front)) continue;
                }
                if (!color_out) continue;
                RGBA col{0, 0, 0, 1};
                for (size_t ch = 0; ch < color_out->regs.size() && ch < 4; ++ch)
                    col[ch] = std::bit_cast<float>(w.reg(color_out->regs[ch])[l]);
                rop_.write_color(x, y, col);
            }
        }
    }
    quads_.clear();
}

// ---- draws ----------------------------------------------------------------

void FunctionalGpu::draw(const DrawPkt& d) {
    DrawRecord rec;
    rec.call_no = d.call_no;
    rec.frame = frame_index_;
    rec.program = regs_[REG_PROGRAM];
    rec.mode = d.mode;
    rec.count = d.count;
    rec.instances = d.instances;
    Counters& c = rec.counters;

    auto pit = programs_.find(regs_[REG_PROGRAM]);
    if (pit == programs_.end()) fail("draw at call {}: program {} was never defined", d.call_no, regs_[REG_PROGRAM]);
    const shader::NativeProgram& np = *pit->second;
    const isa::Program* vs = np.stage(shader::Stage::Vertex);
    const isa::Program* fs = np.stage(shader::Stage::Fragment);
    if (!vs || !fs) fail("draw at call {}: program {} lacks a vertex or fragment shader", d.call_no, regs_[REG_PROGRAM]);

    const uint64_t uaddr = uint64_t(regs_[REG_UNIFORM_ADDR_LO]) | uint64_t(regs_[REG_UNIFORM_ADDR_HI]) << 32;
    uniform_bytes_ = regs_[REG_UNIFORM_SIZE];
    uniforms_ = uniform_bytes_ ? mem_.at(uaddr, uniform_bytes_) : nullptr;
    warp_.uniforms = uniforms_;
    warp_.uniform_bytes = uniform_bytes_;
    warp_.sampler = &tex_;

    RopState rs = RopState::from(regs_, targets_);
    rop_.set_state(rs);
    rop_.reset_counters();
    tex_.reset_counters();
    clipper_.reset_stats();
    raster_.reset_stats();

    // The rasterizer's bounds: the viewport (which clipping would have cut
    // to), the scissor box and the render target.
    const Viewport vp{float(int32_t(regs_[REG_VIEWPORT_X])), float(int32_t(regs_[REG_VIEWPORT_Y])),
                      float(int32_t(regs_[REG_VIEWPORT_W])), float(int32_t(regs_[REG_VIEWPORT_H])),
                      bits_f32(regs_[REG_DEPTH_NEAR]), bits_f32(regs_[REG_DEPTH_FAR])};
    Rect bounds{int32_t(regs_[REG_VIEWPORT_X]), int32_t(regs_[REG_VIEWPORT_Y]),
                int32_t(regs_[REG_VIEWPORT_X]) + int32_t(regs_[REG_VIEWPORT_W]),
                int32_t(regs_[REG_VIEWPORT_Y]) + int32_t(regs_[REG_VIEWPORT_H])};
    const SurfaceDesc& any = targets_.color.valid() ? targets_.color : targets_.depth.valid() ? targets_.depth : targets_.stencil;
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
    raster_.set_bounds(bounds);
    const bool early_z = use_early_z(*fs, regs_);
    rec.early_z = early_z;
    const bool cull_on = regs_[REG_CULL_ENABLE] != 0;
    const uint32_t cull = cull_on ? regs_[REG_CULL_FACE] : 0;
    const bool ccw_front = regs_[REG_FRONT_FACE] == GL_CCW;
    const bool poly_offset = regs_[REG_POLY_OFFSET_ENABLE] != 0;
    const bool discard_all = regs_[REG_RASTERIZER_DISCARD] != 0;
    const float line_width = bits_f32(regs_[REG_LINE_WIDTH]);

    // Indices.
    std::vector<uint32_t> indices(d.count);
    if (d.index_size) {
        const uint8_t* ib = mem_.at(d.index_address, uint64_t(d.count) * d.index_size);
        for (uint32_t i = 0; i < d.count; ++i) {
            if (d.index_size == 1) indices[i] = ib[i];
            else if (d.index_size == 2) indices[i] = uint32_t(ib[2 * i]) | uint32_t(ib[2 * i + 1]) << 8;
            else std::memcpy(&indices[i], ib + 4 * i, 4);
        }
    } else {
        for (uint32_t i = 0; i < d.count; ++i) indices[i] = d.first + i;
    }
    const uint32_t restart = d.index_size == 1 ? 0xffu : d.index_size == 2 ? 0xffffu : 0xffffffffu;
    const bool use_restart = d.index_size && regs_[REG_PRIMITIVE_RESTART];

    uint32_t slots = 0;
    for (const auto& o : vs->outputs)
        if (o.builtin == isa::Builtin::None) slots = std::max(slots, (o.location + o.locations) * 4);

    std::vector<Primitive> prims;
    std::vector<std::array<WindowVertex, 3>> tris;
    for (uint32_t inst = 0; inst < d.instances; ++inst) {
        vstore_.reset(slots);
        warp_.prepare(*vs, cfg_.warp_width);
        // Vertex shading, with a FIFO post-transform cache.
        std::vector<uint32_t> refs(d.count, UINT32_MAX);
        std::deque<std::pair<uint32_t, uint32_t>> fifo;  // index, vertex id
        std::unordered_map<uint32_t, uint32_t> in_fifo;
        std::vector<std::pair<uint32_t, uint32_t>> batch;
        for (uint32_t i = 0; i < d.count; ++i) {
            const uint32_t idx = indices[i];
            if (use_restart && idx == restart) continue;
            auto hit = in_fifo.find(idx);
            if (hit != in_fifo.end()) {
                refs[i] = hit->second;
                ++c.vs_cache_hits;
                continue;
            }
            const uint32_t id = vstore_.add();
            refs[i] = id;
            batch.emplace_back(idx, id);
            if (cfg_.vertex_cache) {
                fifo.emplace_back(idx, id);
                in_fifo[idx] = id;
                if (fifo.size() > cfg_.vertex_cache) {
                    in_fifo.erase(fifo.front().first);
                    fifo.pop_front();
                }
            }
            if (batch.size() == cfg_.warp_width) {
                shade_vertices(*vs, batch, inst, c);
                batch.clear();
            }
        }
        if (!batch.empty()) shade_vertices(*vs, batch, inst, c);

        // Primitive assembly, split at restart indices.
        prims.clear();
        uint32_t start = 0;
        for (uint32_t i = 0; i <= d.count; ++i) {
            if (i == d.count || refs[i] == UINT32_MAX) {
                if (i > start) assemble(d.mode, refs.data() + start, i - start, prims);
                start = i + 1;
            }
        }
        c.ia_primitives += prims.size();
        if (discard_all) continue;

        // Clipping, culling, rasterization; fragments in batches.
        warp_.prepare(*fs, cfg_.warp_width);
        prims_.clear();
        for (const Primitive& p : prims) {
            ++c.c_invocations;
            if (p.count == 3) {
                tris.clear();
                bool front = true;
                clipper_.triangle(vstore_, p, vp, ccw_front, cull, tris, front);
                c.c_primitives += tris.size();
                for (const auto& t : tris) raster_.triangle(t, front, p.provoking, prims_, quads_);
            } else if (p.count == 2) {
                WindowVertex w[2];
                if (clipper_.line(vstore_, p, vp, w)) {
                    ++c.c_primitives;
                    raster_.line(w[0], w[1], line_width, p.provoking, prims_, quads_);
                }
            } else {
                WindowVertex w;
                if (clipper_.point(vstore_, p, vp, w)) {
                    ++c.c_primitives;
                    float size = vs->output(isa::Builtin::PointSize) ? vstore_.point_size(p.v[0]) : 1.0f;
                    raster_.point(w, size, prims_, quads_);
                }
            }
            if (quads_.size() >= cfg_.fragment_batch) shade_fragments(*fs, early_z, poly_offset, c);
        }
        shade_fragments(*fs, early_z, poly_offset, c);
    }

    c.ia_vertices = uint64_t(d.count) * d.instances;
    const ClipStats& cs = clipper_.stats();
    c.c_clipped = cs.clipped;
    c.c_rejected = cs.rejected;
    c.c_culled = cs.culled;
    const RasterStats& rst = raster_.stats();
    c.rs_triangles = rst.triangles;
    c.rs_tiles = rst.tiles;
    c.rs_quads = rst.quads;
    c.rs_pixels = rst.pixels;
    const RopCounters& rc = rop_.counters();
    c.hiz_tests = rc.hiz_tests;
    c.hiz_rejects = rc.hiz_rejects;
    c.depth_pass = rc.depth_pass;
    c.depth_fail = rc.depth_fail;
    c.stencil_pass = rc.stencil_pass;
    c.stencil_fail = rc.stencil_fail;
    c.pixels_written = rc.pixels_written;
    c.pixels_blended = rc.blended;
    const TextureCounters& tc = tex_.counters();
    c.tex_requests = tc.requests;
    c.tex_nearest_lookups = tc.lookups[size_t(FilterMode::Nearest)];
    c.tex_bilinear_lookups = tc.lookups[size_t(FilterMode::Bilinear)];
    c.tex_trilinear_lookups = tc.lookups[size_t(FilterMode::Trilinear)];
    c.tex_anisotropic_lookups = tc.lookups[size_t(FilterMode::Anisotropic)];
    c.tex_nearest_texels = tc.texels[size_t(FilterMode::Nearest)];
    c.tex_bilinear_texels = tc.texels[size_t(FilterMode::Bilinear)];
    c.tex_trilinear_texels = tc.texels[size_t(FilterMode::Trilinear)];
    c.tex_anisotropic_texels = tc.texels[size_t(FilterMode::Anisotropic)];
    c.tex_anisotropic_probes = tc.probes[size_t(FilterMode::Anisotropic)];
    frame_counters_.add(c);
    totals_.add(c);
    draws_.push_back(std::move(rec));
}

}  // namespace gpusim::func
