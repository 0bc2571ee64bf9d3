#include "isa/interpreter.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

#include "common/error.hpp"
#include "common/half.hpp"

namespace gpusim::isa {

uint32_t WarpTrace::end_tex() {
    std::sort(lines.begin() + open_begin, lines.end());
    lines.erase(std::unique(lines.begin() + open_begin, lines.end()), lines.end());
    Tex t{open_begin,
          static_cast<uint32_t>(lines.size()),
          static_cast<uint32_t>(texels - open_texels),
          {},
          {},
          format};
    format = 0;
    for (size_t m = 0; m < 4; ++m) {
        t.mode_texels[m] = static_cast<uint32_t>(mode_texels[m] - open_mode_texels[m]);
        t.mode_probes[m] = static_cast<uint32_t>(mode_probes[m] - open_mode_probes[m]);
    }
    tex.push_back(t);
    return static_cast<uint32_t>(tex.size() - 1);
}

void Warp::prepare(const Program& p, uint32_t warp_width) {
    if (warp_width == 0 || warp_width > kMaxWarpWidth || warp_width % 4)
        fail("warp width {} must be a multiple of 4 from 4 to {}", warp_width, kMaxWarpWidth);
    width = warp_width;
    regs.assign(size_t(p.num_regs) * width, 0);
    for (size_t c = 0; c < p.consts.size(); ++c)
        for (uint32_t l = 0; l < width; ++l) regs[c * width + l] = p.consts[c];
    killed = 0;
}

void Interpolator::interpolate_at_offset(uint32_t, uint8_t, uint64_t, const float*, const float*,
                                         float*) {
    fail("this interpolator has no primitive to interpolate at an offset from the pixel centre");
}

void Interpolator::interpolate_at_sample(uint32_t, uint8_t, uint64_t, const uint32_t*, float*) {
    fail("this interpolator has no primitive to interpolate at a sample");
}

namespace {

inline float F(uint32_t u) {
    return std::bit_cast<float>(u);
}
inline uint32_t U(float f) {
    return std::bit_cast<uint32_t>(f);
}
inline uint32_t B(bool b) {
    return b ? 0xffffffffu : 0u;
}

// The low `bits` bits set (bits >= 32: all of them).
inline uint32_t low_ones(uint32_t bits) {
    return bits >= 32 ? ~0u : (1u << bits) - 1u;
}
inline uint32_t bit_reverse(uint32_t a) {
    a = ((a >> 1) & 0x55555555u) | ((a & 0x55555555u) << 1);
    a = ((a >> 2) & 0x33333333u) | ((a & 0x33333333u) << 2);
    a = ((a >> 4) & 0x0f0f0f0fu) | ((a & 0x0f0f0f0fu) << 4);
    a = ((a >> 8) & 0x00ff00ffu) | ((a & 0x00ff00ffu) << 8);
    return (a >> 16) | (a << 16);
}
inline uint32_t f2i(float f) {
    if (std::isnan(f)) return 0;
    if (f >= 2147483647.0f) return 0x7fffffffu;
    if (f <= -2147483648.0f) return 0x80000000u;
    return static_cast<uint32_t>(static_cast<int32_t>(f));
}
inline uint32_t f2u(float f) {
    if (std::isnan(f) || f <= 0.0f) return 0;
    if (f >= 4294967295.0f) return 0xffffffffu;
    return static_cast<uint32_t>(f);
}
inline uint32_t idiv(uint32_t a, uint32_t b) {
    auto x = static_cast<int32_t>(a), y = static_cast<int32_t>(b);
    if (y == 0) return 0xffffffffu;
    if (x == std::numeric_limits<int32_t>::min() && y == -1) return a;
    return static_cast<uint32_t>(x / y);
}
inline uint32_t irem(uint32_t a, uint32_t b) {
    auto x = static_cast<int32_t>(a), y = static_cast<int32_t>(b);
    if (y == 0) return a;
    if (y == -1) return 0;
    return static_cast<uint32_t>(x % y);
}
inline uint32_t imod(uint32_t a, uint32_t b) {
    auto x = static_cast<int32_t>(a), y = static_cast<int32_t>(b);
    if (y == 0) return a;
    if (y == -1) return 0;
    int32_t r = x % y;
    if (r != 0 && ((r < 0) != (y < 0))) r += y;
    return static_cast<uint32_t>(r);
}
inline float round_even(float x) {
    return std::nearbyint(x);
}  // default rounding mode: to nearest even

inline float sign(float x) {
    return x > 0 ? 1.0f : x < 0 ? -1.0f : x;
}  // keeps -0, +0 and NaN

template <uint32_t W>
struct Exec {
    const Program& p;
    Warp& w;
    uint32_t* R;
    // Execution masks, in the style of predicated SIMD: a lane runs when it
    // is present, alive (not killed), and its condition, break and continue
    // masks are all set.
    uint64_t alive, cond, brk, cont, exec;
    bool full;
    alignas(64) uint32_t mv[W];  // exec as 0 / ~0 per lane
    std::vector<uint64_t> cond_stack;
    struct LoopFrame {
        uint64_t brk, cont;
        uint64_t iterations;
    };
    std::vector<LoopFrame> loop_stack;

    Exec(const Program& prog, Warp& warp) : p(prog), w(warp), R(warp.regs.data()) {
        const uint64_t all = W == 64 ? ~0ull : (1ull << W) - 1;
        alive = w.lanes & all;
        cond = brk = cont = all;
        update();
    }

    void update() {
        exec = alive & cond & brk & cont;
        const uint64_t all = W == 64 ? ~0ull : (1ull << W) - 1;
        full = exec == all;
        for (uint32_t l = 0; l < W; ++l) mv[l] = B((exec >> l) & 1);
    }

    uint32_t* r(uint32_t i) { return R + size_t(i) * W; }
    const float* fr(uint32_t i) { return reinterpret_cast<const float*>(R + size_t(i) * W); }

    uint64_t truth(uint32_t reg) {
        const uint32_t* a = r(reg);
        uint64_t m = 0;
        for (uint32_t l = 0; l < W; ++l) m |= uint64_t(a[l] != 0) << l;
        return m & exec;
    }

    template <typename Fn>
    void u1(const Instr& in, Fn f) {
        uint32_t* d = r(in.dst);
        const uint32_t* a = r(in.src[0]);
        if (full) {
            for (uint32_t l = 0; l < W; ++l) d[l] = f(a[l]);
        } else {
            for (uint32_t l = 0; l < W; ++l) {
                uint32_t v = f(a[l]);
                d[l] = (v & mv[l]) | (d[l] & ~mv[l]);
            }
        }
    }
    template <typename Fn>
    void u2(const Instr& in, Fn f) {
        uint32_t* d = r(in.dst);
        const uint32_t* a = r(in.src[0]);
        const uint32_t* b = r(in.src[1]);
        if (full) {
            for (uint32_t l = 0; l < W; ++l) d[l] = f(a[l], b[l]);
        } else {
            for (uint32_t l = 0; l < W; ++l) {
                uint32_t v = f(a[l], b[l]);
                d[l] = (v & mv[l]) | (d[l] & ~mv[l]);
            }
        }
    }
    template <typename Fn>
    void u3(const Instr& in, Fn f) {
        uint32_t* d = r(in.dst);
        const uint32_t* a = r(in.src[0]);
        const uint32_t* b = r(in.src[1]);
        const uint32_t* c = r(in.src[2]);
        if (full) {
            for (uint32_t l = 0; l < W; ++l) d[l] = f(a[l], b[l], c[l]);
        } else {
            for (uint32_t l = 0; l < W; ++l) {
                uint32_t v = f(a[l], b[l], c[l]);
                d[l] = (v & mv[l]) | (d[l] & ~mv[l]);
            }
        }
    }

    void deriv(const Instr& in, bool x) {
        const float* a = fr(in.src[0]);
        float tmp[W];
        const bool fine = in.flags & kDerivFine;
        for (uint32_t q = 0; q < W; q += 4) {
            // Lanes of a quad: 0 (x, y), 1 (x+1, y), 2 (x, y+1), 3 (x+1, y+1).
            if (x) {
                float top = a[q + 1] - a[q + 0];
                float bottom = fine ? a[q + 3] - a[q + 2] : top;
                tmp[q + 0] = tmp[q + 1] = top;
                tmp[q + 2] = tmp[q + 3] = bottom;
            } else {
                float left = a[q + 2] - a[q + 0];
                float right = fine ? a[q + 3] - a[q + 1] : left;
                tmp[q + 0] = tmp[q + 2] = left;
                tmp[q + 1] = tmp[q + 3] = right;
            }
        }
        uint32_t* d = r(in.dst);
        for (uint32_t l = 0; l < W; ++l) d[l] = (U(tmp[l]) & mv[l]) | (d[l] & ~mv[l]);
    }

    void tex(const Instr& in) {
        const TexOperands& t = p.tex[in.imm];
        if (!w.sampler) fail("{}: TEX without a texture unit", p.name);
        TextureSampler::Request req;
        req.op = &t;
        req.width = W;
        req.mask = exec;
        req.quads = w.quads;
        req.num_coords = t.num_coords;
        for (uint32_t c = 0; c < t.num_coords; ++c) req.coord[c] = fr(t.coord[c]);
        req.num_extra = t.num_extra;
        for (uint32_t e = 0; e < t.num_extra; ++e) req.extra[e] = fr(t.extra[e]);
        alignas(64) float out[4][W];
        float* outs[4] = {out[0], out[1], out[2], out[3]};
        if (t.slot_reg == TexOperands::kNoSlotReg) {
            w.sampler->sample(req, outs);
        } else {
            // A sampler array indexed at run time: one request per slot the
            // lanes choose (one, where the index is dynamically uniform).
            const uint32_t* ix = r(t.slot_reg);
            TexOperands one = t;
            one.slot_reg = TexOperands::kNoSlotReg;
            req.op = &one;
            for (uint64_t left = exec; left;) {
                const uint32_t e = std::min(ix[std::countr_zero(left)], uint32_t(t.slots) - 1);
                uint64_t mask = 0;
                for (uint64_t m = left; m; m &= m - 1) {
                    const uint32_t l = uint32_t(std::countr_zero(m));
                    if (std::min(ix[l], uint32_t(t.slots) - 1) == e) mask |= 1ull << l;
                }
                one.slot = uint8_t(t.slot + e);
                req.mask = mask;
                w.sampler->sample(req, outs);
                left &= ~mask;
            }
        }
        for (uint32_t c = 0; c < 4; ++c) {
            uint32_t* d = r(t.dst[c]);
            for (uint32_t l = 0; l < W; ++l) d[l] = (U(out[c][l]) & mv[l]) | (d[l] & ~mv[l]);
        }
    }

    void txs(const Instr& in) {
        const TexOperands& t = p.tex[in.imm];
        if (!w.sampler) fail("{}: TXS without a texture unit", p.name);
        const uint32_t* lod = r(t.extra[0]);
        uint32_t* dw = r(t.dst[0]);
        uint32_t* dh = r(t.dst[1]);
        // The depth only where the lowering asked for three components.
        uint32_t* dd = t.dst[2] != t.dst[0] ? r(t.dst[2]) : nullptr;
        const uint32_t* ix = t.slot_reg == TexOperands::kNoSlotReg ? nullptr : r(t.slot_reg);
        for (uint32_t l = 0; l < W; ++l) {
            if (!((exec >> l) & 1)) continue;
            uint32_t s[3];
            const uint32_t slot = t.slot + (ix ? std::min(ix[l], uint32_t(t.slots) - 1) : 0u);
            if (t.query == TexOperands::Levels) {
                dw[l] = w.sampler->levels(slot);
                continue;
            }
            w.sampler->size(slot, static_cast<int32_t>(lod[l]), s);
            dw[l] = s[0];
            dh[l] = s[1];
            if (dd) dd[l] = s[2];
        }
    }

    void ipa_at(const Instr& in) {
        if (!w.interp) fail("{}: {} without an interpolator", p.name, op_info(in.op).name);
        alignas(64) float tmp[W];
        if (in.op == Op::IPAO)
            w.interp->interpolate_at_offset(in.imm, in.flags, exec, fr(in.src[0]), fr(in.src[1]),
                                            tmp);
        else
            w.interp->interpolate_at_sample(in.imm, in.flags, exec, r(in.src[0]), tmp);
        uint32_t* d = r(in.dst);
        for (uint32_t l = 0; l < W; ++l) d[l] = (U(tmp[l]) & mv[l]) | (d[l] & ~mv[l]);
    }

    void ipa(const Instr& in) {
        if (!w.interp) fail("{}: IPA without an interpolator", p.name);
        alignas(64) float tmp[W];
        w.interp->interpolate(in.imm, in.flags, exec, tmp);
        uint32_t* d = r(in.dst);
        for (uint32_t l = 0; l < W; ++l) d[l] = (U(tmp[l]) & mv[l]) | (d[l] & ~mv[l]);
    }

    void ldu(const Instr& in) {
        uint32_t* d = r(in.dst);
        const uint32_t block = uint32_t(in.flags >> 1) & 15u;
        const uint8_t* base = w.uniforms;
        uint32_t bytes = w.uniform_bytes;
        if (block) {
            base = block <= w.blocks.size() ? w.blocks[block - 1] : nullptr;
            bytes = block <= w.blocks.size() ? w.block_bytes[block - 1] : 0;
        }
        if (in.flags & kLduBlockIndexed) {
            // An element of an array of blocks chosen per lane (out of range: 0).
            const uint32_t* e = r(in.src[1]);
            const uint32_t* a = (in.flags & kLduIndexed) ? r(in.src[0]) : nullptr;
            for (uint32_t l = 0; l < W; ++l) {
                if (!((exec >> l) & 1)) continue;
                const uint64_t b = uint64_t(block) + e[l];
                const uint8_t* lb = b >= 1 && b <= w.blocks.size() ? w.blocks[b - 1] : nullptr;
                const uint32_t n = b >= 1 && b <= w.blocks.size() ? w.block_bytes[b - 1] : 0;
                const uint64_t off = uint64_t(in.imm) + (a ? a[l] : 0);
                uint32_t v = 0;
                if (lb && off + 4 <= n) std::memcpy(&v, lb + off, 4);
                d[l] = v;
            }
            return;
        }
        auto load = [&](uint64_t off) -> uint32_t {
            if (off + 4 > bytes || !base) return 0;
            uint32_t v;
            std::memcpy(&v, base + off, 4);
            return v;
        };
        if (!(in.flags & kLduIndexed)) {
            uint32_t v = load(in.imm);
            for (uint32_t l = 0; l < W; ++l) d[l] = (v & mv[l]) | (d[l] & ~mv[l]);
            return;
        }
        const uint32_t* a = r(in.src[0]);
        for (uint32_t l = 0; l < W; ++l) {
            uint32_t v = load(uint64_t(in.imm) + a[l]);
            d[l] = (v & mv[l]) | (d[l] & ~mv[l]);
        }
    }

    // Register arrays: imm is the first register, src[2] the length.
    void ldr(const Instr& in) {
        const uint32_t* idx = r(in.src[0]);
        uint32_t* d = r(in.dst);
        const uint32_t len = in.src[2];
        for (uint32_t l = 0; l < W; ++l) {
            if (!((exec >> l) & 1)) continue;
            d[l] = idx[l] < len ? R[size_t(in.imm + idx[l]) * W + l] : 0;
        }
    }
    void str(const Instr& in) {
        const uint32_t* idx = r(in.src[0]);
        const uint32_t* v = r(in.src[1]);
        const uint32_t len = in.src[2];
        for (uint32_t l = 0; l < W; ++l) {
            if (!((exec >> l) & 1) || idx[l] >= len) continue;
            R[size_t(in.imm + idx[l]) * W + l] = v[l];
        }
    }

    // Patch memory (tessellation stages): dword imm + a of each lane's patch.
    void ldp(const Instr& in, bool output) {
        const uint32_t* idx = r(in.src[0]);
        uint32_t* d = r(in.dst);
        for (uint32_t l = 0; l < W; ++l) {
            if (!((exec >> l) & 1)) continue;
            const uint64_t at = uint64_t(in.imm) + idx[l];
            const uint32_t* mem = output ? w.patch_out[l] : w.patch_in[l];
            d[l] = mem && at < (output ? kPatchDwords : w.patch_in_dwords) ? mem[at] : 0;
        }
    }
    void stpo(const Instr& in) {
        const uint32_t* idx = r(in.src[0]);
        const uint32_t* v = r(in.src[1]);
        for (uint32_t l = 0; l < W; ++l) {
            if (!((exec >> l) & 1)) continue;
            const uint64_t at = uint64_t(in.imm) + idx[l];
            if (w.patch_out[l] && at < kPatchDwords) w.patch_out[l][at] = v[l];
        }
    }

    // Geometry output: each running lane's outputs become a vertex (stream
    // 0 only; vertices of other streams go nowhere, as no transform
    // feedback takes them).
    void emit(const Instr& in) {
        if (in.imm != 0) return;
        for (uint32_t l = 0; l < W; ++l) {
            GeometryOut* o = w.geom_out[l];
            if (!((exec >> l) & 1) || !o || o->vertices >= o->max_vertices) continue;
            for (const IoVar& out : p.outputs)
                for (uint16_t reg : out.regs) o->values.push_back(r(reg)[l]);
            o->starts.push_back(o->cut ? 1 : 0);
            o->cut = false;
            ++o->vertices;
        }
    }
    void cut(const Instr& in) {
        if (in.imm != 0) return;
        for (uint32_t l = 0; l < W; ++l)
            if (((exec >> l) & 1) && w.geom_out[l]) w.geom_out[l]->cut = true;
    }

    void run() {
        const Instr* code = p.code.data();
        const size_t n = p.code.size();
        size_t pc = 0;
        ExecStats& st = w.stats;
        WarpTrace* trace = w.trace;
        // The active lanes, counted again only when the mask changes (a
        // popcount is a library call on the baseline x86-64 target).
        uint64_t counted = exec;
        uint32_t lanes = static_cast<uint32_t>(std::popcount(exec));
        while (pc < n) {
            const Instr& in = code[pc];
            ++st.warp_instructions.by_class[static_cast<size_t>(op_class(in.op))];
            if (exec != counted) {
                counted = exec;
                lanes = static_cast<uint32_t>(std::popcount(exec));
            }
            st.lane_instructions += lanes;
            if (trace) {
                uint32_t tex_index = 0;
                if (in.op == Op::TEX || in.op == Op::TXS) {
                    trace->begin_tex();
                    if (in.op == Op::TEX)
                        tex(in);
                    else
                        txs(in);
                    tex_index = trace->end_tex();
                }
                // Built in its place: a temporary written field by field and
                // copied 8 bytes at a time stalls on store forwarding.
                trace->ops.emplace_back(static_cast<uint32_t>(pc), tex_index,
                                        static_cast<uint8_t>(lanes));
                if (in.op == Op::TEX || in.op == Op::TXS) {
                    ++pc;
                    continue;
                }
            }
            size_t next = pc + 1;
            switch (in.op) {
                case Op::MOV:
                    u1(in, [](uint32_t a) { return a; });
                    break;
                case Op::FADD:
                    u2(in, [](uint32_t a, uint32_t b) { return U(F(a) + F(b)); });
                    break;
                case Op::FSUB:
                    u2(in, [](uint32_t a, uint32_t b) { return U(F(a) - F(b)); });
                    break;
                case Op::FMUL:
                    u2(in, [](uint32_t a, uint32_t b) { return U(F(a) * F(b)); });
                    break;
                case Op::FMAD:
                    // Two roundings: the build uses -ffp-contract=off.
                    u3(in,
                       [](uint32_t a, uint32_t b, uint32_t c) { return U(F(a) * F(b) + F(c)); });
                    break;
                case Op::FFMA:
                    u3(in, [](uint32_t a, uint32_t b, uint32_t c) {
                        return U(std::fma(F(a), F(b), F(c)));
                    });
                    break;
                case Op::FMIN:
                    u2(in, [](uint32_t a, uint32_t b) { return U(std::fmin(F(a), F(b))); });
                    break;
                case Op::FMAX:
                    u2(in, [](uint32_t a, uint32_t b) { return U(std::fmax(F(a), F(b))); });
                    break;
                case Op::FABS:
                    u1(in, [](uint32_t a) { return a & 0x7fffffffu; });
                    break;
                case Op::FNEG:
                    u1(in, [](uint32_t a) { return a ^ 0x80000000u; });
                    break;
                case Op::FSAT:
                    u1(in, [](uint32_t a) {
                        float f = F(a);
                        return U(f > 0.0f ? (f < 1.0f ? f : 1.0f) : 0.0f);
                    });
                    break;
                case Op::FFLOOR:
                    u1(in, [](uint32_t a) { return U(std::floor(F(a))); });
                    break;
                case Op::FCEIL:
                    u1(in, [](uint32_t a) { return U(std::ceil(F(a))); });
                    break;
                case Op::FTRUNC:
                    u1(in, [](uint32_t a) { return U(std::trunc(F(a))); });
                    break;
                case Op::FRNDE:
                    u1(in, [](uint32_t a) { return U(round_even(F(a))); });
                    break;
                case Op::FFRACT:
                    u1(in, [](uint32_t a) { return U(F(a) - std::floor(F(a))); });
                    break;
                case Op::FSIGN:
                    u1(in, [](uint32_t a) { return U(sign(F(a))); });
                    break;
                case Op::FEQ:
                    u2(in, [](uint32_t a, uint32_t b) { return B(F(a) == F(b)); });
                    break;
                case Op::FNE:
                    u2(in, [](uint32_t a, uint32_t b) { return B(!(F(a) == F(b))); });
                    break;
                case Op::FLT:
                    u2(in, [](uint32_t a, uint32_t b) { return B(F(a) < F(b)); });
                    break;
                case Op::FLE:
                    u2(in, [](uint32_t a, uint32_t b) { return B(F(a) <= F(b)); });
                    break;
                case Op::FGT:
                    u2(in, [](uint32_t a, uint32_t b) { return B(F(a) > F(b)); });
                    break;
                case Op::FGE:
                    u2(in, [](uint32_t a, uint32_t b) { return B(F(a) >= F(b)); });
                    break;
                case Op::FUNORD:
                    u2(in, [](uint32_t a, uint32_t b) {
                        return B(std::isnan(F(a)) || std::isnan(F(b)));
                    });
                    break;
                case Op::FISNAN:
                    u1(in, [](uint32_t a) { return B(std::isnan(F(a))); });
                    break;
                case Op::FISINF:
                    u1(in, [](uint32_t a) { return B(std::isinf(F(a))); });
                    break;
                case Op::SEL:
                    u3(in, [](uint32_t a, uint32_t b, uint32_t c) { return a ? b : c; });
                    break;
                case Op::IADD:
                    u2(in, [](uint32_t a, uint32_t b) { return a + b; });
                    break;
                case Op::ISUB:
                    u2(in, [](uint32_t a, uint32_t b) { return a - b; });
                    break;
                case Op::IMUL:
                    u2(in, [](uint32_t a, uint32_t b) { return a * b; });
                    break;
                case Op::IDIV:
                    u2(in, idiv);
                    break;
                case Op::UDIV:
                    u2(in, [](uint32_t a, uint32_t b) { return b ? a / b : 0xffffffffu; });
                    break;
                case Op::IREM:
                    u2(in, irem);
                    break;
                case Op::IMOD:
                    u2(in, imod);
                    break;
                case Op::UMOD:
                    u2(in, [](uint32_t a, uint32_t b) { return b ? a % b : a; });
                    break;
                case Op::INEG:
                    u1(in, [](uint32_t a) { return 0u - a; });
                    break;
                case Op::IABS:
                    u1(in, [](uint32_t a) { return int32_t(a) < 0 ? 0u - a : a; });
                    break;
                case Op::ISIGN:
                    u1(in, [](uint32_t a) {
                        return int32_t(a) > 0 ? 1u : int32_t(a) < 0 ? 0xffffffffu : 0u;
                    });
                    break;
                case Op::IMIN:
                    u2(in, [](uint32_t a, uint32_t b) { return int32_t(a) < int32_t(b) ? a : b; });
                    break;
                case Op::IMAX:
                    u2(in, [](uint32_t a, uint32_t b) { return int32_t(a) > int32_t(b) ? a : b; });
                    break;
                case Op::UMIN:
                    u2(in, [](uint32_t a, uint32_t b) { return a < b ? a : b; });
                    break;
                case Op::UMAX:
                    u2(in, [](uint32_t a, uint32_t b) { return a > b ? a : b; });
                    break;
                case Op::AND:
                    u2(in, [](uint32_t a, uint32_t b) { return a & b; });
                    break;
                case Op::OR:
                    u2(in, [](uint32_t a, uint32_t b) { return a | b; });
                    break;
                case Op::XOR:
                    u2(in, [](uint32_t a, uint32_t b) { return a ^ b; });
                    break;
                case Op::NOT:
                    u1(in, [](uint32_t a) { return ~a; });
                    break;
                case Op::SHL:
                    u2(in, [](uint32_t a, uint32_t b) { return a << (b & 31); });
                    break;
                case Op::SHR:
                    u2(in, [](uint32_t a, uint32_t b) { return a >> (b & 31); });
                    break;
                case Op::ASR:
                    u2(in, [](uint32_t a, uint32_t b) { return uint32_t(int32_t(a) >> (b & 31)); });
                    break;
                case Op::IEQ:
                    u2(in, [](uint32_t a, uint32_t b) { return B(a == b); });
                    break;
                case Op::INE:
                    u2(in, [](uint32_t a, uint32_t b) { return B(a != b); });
                    break;
                case Op::ILT:
                    u2(in, [](uint32_t a, uint32_t b) { return B(int32_t(a) < int32_t(b)); });
                    break;
                case Op::ILE:
                    u2(in, [](uint32_t a, uint32_t b) { return B(int32_t(a) <= int32_t(b)); });
                    break;
                case Op::ULT:
                    u2(in, [](uint32_t a, uint32_t b) { return B(a < b); });
                    break;
                case Op::ULE:
                    u2(in, [](uint32_t a, uint32_t b) { return B(a <= b); });
                    break;
                case Op::F2I:
                    u1(in, [](uint32_t a) { return f2i(F(a)); });
                    break;
                case Op::F2U:
                    u1(in, [](uint32_t a) { return f2u(F(a)); });
                    break;
                case Op::I2F:
                    u1(in, [](uint32_t a) { return U(float(int32_t(a))); });
                    break;
                case Op::U2F:
                    u1(in, [](uint32_t a) { return U(float(a)); });
                    break;
                case Op::F2F16:
                    u1(in, [](uint32_t a) { return uint32_t(float_to_half(F(a))); });
                    break;
                case Op::F162F:
                    u1(in, [](uint32_t a) { return U(half_to_float(uint16_t(a))); });
                    break;
                case Op::BITCNT:
                    u1(in, [](uint32_t a) { return uint32_t(std::popcount(a)); });
                    break;
                case Op::BREV:
                    u1(in, bit_reverse);
                    break;
                case Op::BFEU:
                    u3(in, [](uint32_t a, uint32_t off, uint32_t bits) {
                        return bits == 0 || off >= 32 ? 0u : (a >> off) & low_ones(bits);
                    });
                    break;
                case Op::BFES:
                    u3(in, [](uint32_t a, uint32_t off, uint32_t bits) {
                        if (bits == 0 || bits > 32 || off + bits > 32) return 0u;
                        return uint32_t(int32_t(a << (32 - off - bits)) >> (32 - bits));
                    });
                    break;
                case Op::BFM:
                    u2(in, [](uint32_t off, uint32_t bits) {
                        return off >= 32 ? 0u : low_ones(bits) << off;
                    });
                    break;
                case Op::FLSB:
                    u1(in, [](uint32_t a) { return a ? uint32_t(std::countr_zero(a)) : ~0u; });
                    break;
                case Op::FMSBU:
                    u1(in,
                       [](uint32_t a) { return a ? 31u - uint32_t(std::countl_zero(a)) : ~0u; });
                    break;
                case Op::FMSBS:
                    u1(in, [](uint32_t a) {
                        const uint32_t v = int32_t(a) < 0 ? ~a : a;
                        return v ? 31u - uint32_t(std::countl_zero(v)) : ~0u;
                    });
                    break;
                case Op::UMULHI:
                    u2(in, [](uint32_t a, uint32_t b) {
                        return uint32_t((uint64_t(a) * uint64_t(b)) >> 32);
                    });
                    break;
                case Op::IMULHI:
                    u2(in, [](uint32_t a, uint32_t b) {
                        return uint32_t(uint64_t(int64_t(int32_t(a)) * int64_t(int32_t(b))) >> 32);
                    });
                    break;
                case Op::RCP:
                    u1(in, [](uint32_t a) { return U(1.0f / F(a)); });
                    break;
                case Op::RSQ:
                    u1(in, [](uint32_t a) { return U(1.0f / std::sqrt(F(a))); });
                    break;
                case Op::SQRT:
                    u1(in, [](uint32_t a) { return U(std::sqrt(F(a))); });
                    break;
                case Op::EXP2:
                    u1(in, [](uint32_t a) { return U(std::exp2(F(a))); });
                    break;
                case Op::LOG2:
                    u1(in, [](uint32_t a) { return U(std::log2(F(a))); });
                    break;
                case Op::SIN:
                    u1(in, [](uint32_t a) { return U(std::sin(F(a))); });
                    break;
                case Op::COS:
                    u1(in, [](uint32_t a) { return U(std::cos(F(a))); });
                    break;
                case Op::DDX:
                    deriv(in, true);
                    break;
                case Op::DDY:
                    deriv(in, false);
                    break;
                case Op::IPA:
                    ipa(in);
                    break;
                case Op::IPAO:
                case Op::IPAS:
                    ipa_at(in);
                    break;
                case Op::LDU:
                    ldu(in);
                    break;
                case Op::LDR:
                    ldr(in);
                    break;
                case Op::STR:
                    str(in);
                    break;
                case Op::LDPI:
                    ldp(in, false);
                    break;
                case Op::LDPO:
                    ldp(in, true);
                    break;
                case Op::STPO:
                    stpo(in);
                    break;
                case Op::EMIT:
                    emit(in);
                    break;
                case Op::CUT:
                    cut(in);
                    break;
                case Op::TEX:
                    tex(in);
                    break;
                case Op::TXS:
                    txs(in);
                    break;
                case Op::KILL: {
                    uint64_t k = truth(in.src[0]);
                    w.killed |= k;
                    alive &= ~k;
                    update();
                    if (!exec) next = in.imm;
                    break;
                }
                case Op::IF: {
                    cond_stack.push_back(cond);
                    cond &= truth(in.src[0]) |
                            ~exec;  // lanes not running keep their bit; they are masked elsewhere
                    update();
                    if (!exec) next = in.imm;  // to the ELSE or ENDIF
                    break;
                }
                case Op::ELSE: {
                    cond = cond_stack.back() & ~cond;
                    update();
                    if (!exec) next = in.imm;  // to the ENDIF
                    break;
                }
                case Op::ENDIF:
                    cond = cond_stack.back();
                    cond_stack.pop_back();
                    update();
                    if (!exec) next = in.imm;
                    break;
                case Op::LOOP:
                    loop_stack.push_back({brk, cont, 0});
                    brk = exec;
                    cont = ~0ull;
                    update();
                    if (!exec) next = in.imm;
                    break;
                case Op::BREAK:
                    brk &= ~truth(in.src[0]);
                    update();
                    if (!exec) next = in.imm;
                    break;
                case Op::CONT:
                    cont &= ~truth(in.src[0]);
                    update();
                    if (!exec) next = in.imm;
                    break;
                case Op::CONTJOIN:
                    cont = ~0ull;
                    update();
                    if (!exec) next = in.imm;
                    break;
                case Op::ENDLOOP: {
                    cont = ~0ull;
                    update();
                    LoopFrame& f = loop_stack.back();
                    if (exec) {
                        if (++f.iterations > kMaxLoopIterations)
                            fail("{}: a loop ran more than {} iterations", p.name,
                                 kMaxLoopIterations);
                        next = in.imm + 1;
                    } else {
                        brk = f.brk;
                        cont = f.cont;
                        loop_stack.pop_back();
                        update();
                    }
                    break;
                }
                case Op::END:
                    return;
                case Op::Count:
                    fail("{}: invalid opcode at {}", p.name, pc);
            }
            pc = next;
        }
    }
};

}  // namespace

namespace {
// Shaders run with denormal floats flushed to zero, inputs and results
// (FTZ and DAZ), as llvmpipe runs them (it sets both in its threads) and
// as most GPUs run fp32; GLSL 4.60 §4.7.1 allows it. The host's mode is
// restored after the warp, whatever happens in it.
struct FlushDenormals {
#if defined(__SSE2__)
    unsigned saved = _mm_getcsr();
    FlushDenormals() {
        _mm_setcsr(saved | 0x8040u);
    }  // FTZ (bit 15), DAZ (bit 6)
    ~FlushDenormals() {
        _mm_setcsr(saved);
    }
#endif
};
}  // namespace

void run(const Program& p, Warp& w) {
    if (w.regs.size() < size_t(p.num_regs) * w.width)
        fail("{}: warp not prepared for this program", p.name);
    const FlushDenormals ftz;
    switch (w.width) {
        case 4:
            Exec<4>(p, w).run();
            break;
        case 8:
            Exec<8>(p, w).run();
            break;
        case 16:
            Exec<16>(p, w).run();
            break;
        case 32:
            Exec<32>(p, w).run();
            break;
        case 64:
            Exec<64>(p, w).run();
            break;
        default:
            fail("warp width {} is not supported (4, 8, 16, 32 or 64)", w.width);
    }
}

}  // namespace gpusim::isa
