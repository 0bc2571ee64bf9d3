// The GLSL.std.450 extended instructions, as scalar ISA code.

#include <algorithm>
#include <cmath>

#include "shader/lowering.hpp"

namespace gpusim::shader::lowering {

// atan of t in [0, 1]: an odd polynomial, maximum error about 1e-5 radians.
uint32_t Lowering::atan_poly(uint32_t t) {
    const float c[6] = {0.9999793128310355f,  -0.3326756418091246f, 0.1938924977115610f,
                        -0.1173503194786851f, 0.0536813784310406f,  -0.0121323213173444f};
    uint32_t t2 = fmul(t, t);
    uint32_t p = fmad(t2, kf(c[5]), kf(c[4]));
    for (int i = 3; i >= 0; --i) p = fmad(t2, p, kf(c[i]));
    return fmul(t, p);
}

uint32_t Lowering::atan2(uint32_t y, uint32_t x) {
    uint32_t ax = emit(Op::FABS, x), ay = emit(Op::FABS, y);
    uint32_t mx = emit(Op::FMAX, ax, ay), mn = emit(Op::FMIN, ax, ay);
    uint32_t t = fmul(mn, emit(Op::RCP, mx));
    t = sel(emit(Op::FEQ, mx, kf(0)), kf(0), t);
    uint32_t p = atan_poly(t);
    p = sel(emit(Op::FGT, ay, ax), fsub(kf(kPi / 2), p), p);
    p = sel(emit(Op::FLT, x, kf(0)), fsub(kf(kPi), p), p);
    return copysign(p, y);
}

uint32_t Lowering::atan1(uint32_t x) {
    uint32_t ax = emit(Op::FABS, x);
    uint32_t big = emit(Op::FGT, ax, kf(1));
    uint32_t t = sel(big, emit(Op::RCP, ax), ax);
    uint32_t p = atan_poly(t);
    p = sel(big, fsub(kf(kPi / 2), p), p);
    return copysign(p, x);
}

// Determinant of an n x n matrix given column-major scalars.
uint32_t Lowering::determinant(const std::vector<uint32_t>& mm, uint32_t n) {
    auto at = [&](uint32_t col, uint32_t row) { return mm[col * n + row]; };
    if (n == 2) return det2(at(0, 0), at(1, 0), at(0, 1), at(1, 1));
    if (n == 3) {
        uint32_t c0 = det2(at(1, 1), at(2, 1), at(1, 2), at(2, 2));
        uint32_t c1 = det2(at(0, 1), at(2, 1), at(0, 2), at(2, 2));
        uint32_t c2 = det2(at(0, 1), at(1, 1), at(0, 2), at(1, 2));
        return fadd(fsub(fmul(at(0, 0), c0), fmul(at(1, 0), c1)), fmul(at(2, 0), c2));
    }
    // 4x4: expansion along the first row with 3x3 minors.
    uint32_t acc = kNone;
    for (uint32_t c = 0; c < 4; ++c) {
        std::vector<uint32_t> minor;
        for (uint32_t cc = 0; cc < 4; ++cc) {
            if (cc == c) continue;
            for (uint32_t r = 1; r < 4; ++r) minor.push_back(at(cc, r));
        }
        uint32_t term = fmul(at(c, 0), determinant(minor, 3));
        acc = acc == kNone ? term : (c % 2 ? fsub(acc, term) : fadd(acc, term));
    }
    return acc;
}

std::vector<uint32_t> Lowering::inverse(const std::vector<uint32_t>& mm, uint32_t n) {
    auto at = [&](uint32_t col, uint32_t row) { return mm[col * n + row]; };
    uint32_t inv_det = emit(Op::RCP, determinant(mm, n));
    std::vector<uint32_t> out(n * n);
    for (uint32_t col = 0; col < n; ++col) {
        for (uint32_t row = 0; row < n; ++row) {
            // inverse[col][row] = cofactor(row, col) / det (the adjugate is the transposed
            // cofactor matrix)
            std::vector<uint32_t> minor;
            for (uint32_t cc = 0; cc < n; ++cc) {
                if (cc == row) continue;
                for (uint32_t rr = 0; rr < n; ++rr)
                    if (rr != col) minor.push_back(at(cc, rr));
            }
            uint32_t cof = n == 2 ? minor[0] : determinant(minor, n - 1);
            if ((row + col) % 2) cof = emit(Op::FNEG, cof);
            out[col * n + row] = fmul(cof, inv_det);
        }
    }
    return out;
}

Val Lowering::glsl(const Inst& in) {
    const uint32_t op = in.operand(3);
    auto a = [&](uint32_t i) -> const Val& { return value(in.operand(4 + i)); };
    auto each1 = [&](auto fn) {
        Val v;
        for (uint32_t r : a(0).r) v.r.push_back(fn(r));
        return v;
    };
    auto each2 = [&](auto fn) {
        const Val& x = a(0);
        const Val& y = a(1);
        Val v;
        for (size_t i = 0; i < x.r.size(); ++i)
            v.r.push_back(fn(x.r[i], y.r.size() == 1 ? y.r[0] : y.r.at(i)));
        return v;
    };
    auto each3 = [&](auto fn) {
        const Val& x = a(0);
        const Val& y = a(1);
        const Val& z = a(2);
        Val v;
        for (size_t i = 0; i < x.r.size(); ++i)
            v.r.push_back(fn(x.r[i], y.r.size() == 1 ? y.r[0] : y.r.at(i),
                             z.r.size() == 1 ? z.r[0] : z.r.at(i)));
        return v;
    };
    switch (op) {
        case GLSLstd450InterpolateAtCentroid:
        case GLSLstd450InterpolateAtSample:
        case GLSLstd450InterpolateAtOffset: {
            // GLSL 4.60 §8.13.2: the interpolant (an input, an element or a
            // member of one) read again at the centroid, a sample or an offset
            // from the pixel centre.
            if (stage != Stage::Fragment)
                unsupported("an interpolation function outside a fragment shader");
            IpaAt at;
            if (op == GLSLstd450InterpolateAtCentroid) {
                at.flags = isa::kInterpCentroid;
            } else if (op == GLSLstd450InterpolateAtSample) {
                at.op = Op::IPAS;
                at.a = scalar(in.operand(5));
            } else {
                const Val& off = value(in.operand(5));
                at.op = Op::IPAO;
                at.a = off.r.at(0);
                at.b = off.r.at(1);
            }
            const Ptr p = pointer(in.operand(4));
            if (vars.at(p.var).kind != Var::InputInterp)
                unsupported("an interpolation function whose interpolant is not a fragment input");
            ipa_at = at;
            Val v = load(p, in.operand(0));
            ipa_at = IpaAt{};
            return v;
        }
        case GLSLstd450Round:
        case GLSLstd450RoundEven:
            return cw1(Op::FRNDE, a(0));
        case GLSLstd450Trunc:
            return cw1(Op::FTRUNC, a(0));
        case GLSLstd450FAbs:
            return cw1(Op::FABS, a(0));
        case GLSLstd450SAbs:
            return cw1(Op::IABS, a(0));
        case GLSLstd450FSign:
            return cw1(Op::FSIGN, a(0));
        case GLSLstd450SSign:
            return cw1(Op::ISIGN, a(0));
        case GLSLstd450Floor:
            return cw1(Op::FFLOOR, a(0));
        case GLSLstd450Ceil:
            return cw1(Op::FCEIL, a(0));
        case GLSLstd450Fract:
            return cw1(Op::FFRACT, a(0));
        case GLSLstd450Radians:
            return each1([&](uint32_t x) { return fmul(x, kf(kPi / 180.0f)); });
        case GLSLstd450Degrees:
            return each1([&](uint32_t x) { return fmul(x, kf(180.0f / kPi)); });
        case GLSLstd450Sin:
            return cw1(Op::SIN, a(0));
        case GLSLstd450Cos:
            return cw1(Op::COS, a(0));
        case GLSLstd450Tan:
            return each1([&](uint32_t x) {
                return fmul(emit(Op::SIN, x), emit(Op::RCP, emit(Op::COS, x)));
            });
        case GLSLstd450Asin:
            return each1(
                [&](uint32_t x) { return atan2(x, emit(Op::SQRT, fsub(kf(1), fmul(x, x)))); });
        case GLSLstd450Acos:
            return each1(
                [&](uint32_t x) { return atan2(emit(Op::SQRT, fsub(kf(1), fmul(x, x))), x); });
        case GLSLstd450Atan:
            return each1([&](uint32_t x) { return atan1(x); });
        case GLSLstd450Atan2:
            return each2([&](uint32_t y, uint32_t x) { return atan2(y, x); });
        case GLSLstd450Sinh:
        case GLSLstd450Cosh:
            return each1([&](uint32_t x) {
                uint32_t e = exp_(x), ei = emit(Op::RCP, e);
                return fmul(op == GLSLstd450Sinh ? fsub(e, ei) : fadd(e, ei), kf(0.5f));
            });
        case GLSLstd450Tanh:
            return each1([&](uint32_t x) {
                uint32_t c = emit(Op::FMIN, emit(Op::FMAX, x, kf(-10.0f)), kf(10.0f));
                uint32_t e = exp_(fmul(c, kf(2.0f)));
                return fmul(fsub(e, kf(1)), emit(Op::RCP, fadd(e, kf(1))));
            });
        case GLSLstd450Asinh:
            return each1([&](uint32_t x) {
                uint32_t ax = emit(Op::FABS, x);
                uint32_t r = log_(fadd(ax, emit(Op::SQRT, fmad(x, x, kf(1)))));
                return copysign(r, x);
            });
        case GLSLstd450Acosh:
            return each1(
                [&](uint32_t x) { return log_(fadd(x, emit(Op::SQRT, fmad(x, x, kf(-1))))); });
        case GLSLstd450Atanh:
            return each1([&](uint32_t x) {
                return fmul(log_(fmul(fadd(kf(1), x), emit(Op::RCP, fsub(kf(1), x)))), kf(0.5f));
            });
        case GLSLstd450Pow:
            return each2(
                [&](uint32_t x, uint32_t y) { return emit(Op::EXP2, fmul(y, emit(Op::LOG2, x))); });
        case GLSLstd450Exp:
            return each1([&](uint32_t x) { return exp_(x); });
        case GLSLstd450Log:
            return each1([&](uint32_t x) { return log_(x); });
        case GLSLstd450Exp2:
            return cw1(Op::EXP2, a(0));
        case GLSLstd450Log2:
            return cw1(Op::LOG2, a(0));
        case GLSLstd450Sqrt:
            return cw1(Op::SQRT, a(0));
        case GLSLstd450InverseSqrt:
            return cw1(Op::RSQ, a(0));
        case GLSLstd450Determinant: {
            const uint32_t n = m.type(m.result_type(in.operand(4))).count;
            return Val{{determinant(a(0).r, n)}};
        }
        case GLSLstd450MatrixInverse: {
            const uint32_t n = m.type(in.operand(0)).count;
            return Val{inverse(a(0).r, n)};
        }
        case GLSLstd450Modf:
        case GLSLstd450ModfStruct: {
            Val frac, whole;
            for (uint32_t x : a(0).r) {
                uint32_t w = emit(Op::FTRUNC, x);
                whole.r.push_back(w);
                frac.r.push_back(fsub(x, w));
            }
            if (op == GLSLstd450Modf) {
                store(pointer(in.operand(5)), whole);
                return frac;
            }
            frac.r.insert(frac.r.end(), whole.r.begin(), whole.r.end());
            return frac;
        }
        case GLSLstd450FMin:
        case GLSLstd450NMin:
            return cw2(Op::FMIN, a(0), a(1));
        case GLSLstd450UMin:
            return cw2(Op::UMIN, a(0), a(1));
        case GLSLstd450SMin:
            return cw2(Op::IMIN, a(0), a(1));
        case GLSLstd450FMax:
        case GLSLstd450NMax:
            return cw2(Op::FMAX, a(0), a(1));
        case GLSLstd450UMax:
            return cw2(Op::UMAX, a(0), a(1));
        case GLSLstd450SMax:
            return cw2(Op::IMAX, a(0), a(1));
        case GLSLstd450FClamp:
        case GLSLstd450NClamp:
            return each3([&](uint32_t x, uint32_t lo, uint32_t hi) {
                return emit(Op::FMIN, emit(Op::FMAX, x, lo), hi);
            });
        case GLSLstd450UClamp:
            return each3([&](uint32_t x, uint32_t lo, uint32_t hi) {
                return emit(Op::UMIN, emit(Op::UMAX, x, lo), hi);
            });
        case GLSLstd450SClamp:
            return each3([&](uint32_t x, uint32_t lo, uint32_t hi) {
                return emit(Op::IMIN, emit(Op::IMAX, x, lo), hi);
            });
        case GLSLstd450FMix:
            return each3(
                [&](uint32_t x, uint32_t y, uint32_t t) { return fmad(t, fsub(y, x), x); });
        case GLSLstd450IMix:
            return each3([&](uint32_t x, uint32_t y, uint32_t t) { return sel(t, y, x); });
        case GLSLstd450Step: {
            // step(edge, x): 0.0 where x < edge, else 1.0.
            const Val& e = a(0);
            const Val& x = a(1);
            Val v;
            for (size_t i = 0; i < x.r.size(); ++i)
                v.r.push_back(emit(Op::AND,
                                   emit(Op::FGE, x.r[i], e.r.size() == 1 ? e.r[0] : e.r.at(i)),
                                   kf(1.0f)));
            return v;
        }
        case GLSLstd450SmoothStep: {
            const Val& e0 = a(0);
            const Val& e1 = a(1);
            const Val& x = a(2);
            Val v;
            for (size_t i = 0; i < x.r.size(); ++i) {
                uint32_t lo = e0.r.size() == 1 ? e0.r[0] : e0.r.at(i);
                uint32_t hi = e1.r.size() == 1 ? e1.r[0] : e1.r.at(i);
                uint32_t t = emit(Op::FSAT, fmul(fsub(x.r[i], lo), emit(Op::RCP, fsub(hi, lo))));
                v.r.push_back(fmul(fmul(t, t), fmad(t, kf(-2.0f), kf(3.0f))));
            }
            return v;
        }
        case GLSLstd450Fma:
            return cw3(Op::FFMA, a(0), a(1), a(2));
        case GLSLstd450Ldexp:
            // x * 2^e in two steps of at most 2^127 each, so that an exponent
            // beyond one float's range still scales a small x (as Mesa's
            // NIR lowers ldexp): e clamped to [-254, 254].
            return each2([&](uint32_t x, uint32_t e) {
                uint32_t c = emit(Op::IMIN, emit(Op::IMAX, e, k(uint32_t(-254))), k(254));
                uint32_t e1 = emit(Op::ASR, c, k(1)), e2 = emit(Op::ISUB, c, e1);
                return fmul(fmul(x, emit(Op::EXP2, emit(Op::I2F, e1))),
                            emit(Op::EXP2, emit(Op::I2F, e2)));
            });
        case GLSLstd450Frexp:
        case GLSLstd450FrexpStruct: {
            // x = significand * 2^exponent, significand in [0.5, 1) (GLSL
            // 4.60 §8.3); zero gives zero and 0. The exponent field less 126,
            // and the bits with the exponent of 0.5.
            Val sig, ex;
            for (uint32_t x : a(0).r) {
                uint32_t zero = emit(Op::FEQ, x, kf(0));
                uint32_t e = emit(Op::ISUB, emit(Op::BFEU, x, k(23), k(8)), k(126));
                ex.r.push_back(sel(zero, k(0), e));
                uint32_t m = emit(Op::OR, emit(Op::AND, x, k(0x807fffffu)), k(0x3f000000u));
                sig.r.push_back(sel(zero, x, m));
            }
            if (op == GLSLstd450Frexp) {
                store(pointer(in.operand(5)), ex);
                return sig;
            }
            sig.r.insert(sig.r.end(), ex.r.begin(), ex.r.end());
            return sig;
        }
        case GLSLstd450FindILsb:
            return cw1(Op::FLSB, a(0));
        case GLSLstd450FindSMsb:
            return cw1(Op::FMSBS, a(0));
        case GLSLstd450FindUMsb:
            return cw1(Op::FMSBU, a(0));
        // GLSL 4.60 §8.4: each component converted to a fixed-point field,
        // the first in the least significant bits.
        case GLSLstd450PackUnorm2x16:
        case GLSLstd450PackSnorm2x16:
        case GLSLstd450PackUnorm4x8:
        case GLSLstd450PackSnorm4x8:
        case GLSLstd450PackHalf2x16: {
            const Val& v = a(0);
            const uint32_t bits = 32 / uint32_t(v.r.size());
            uint32_t acc = kNone;
            for (size_t i = 0; i < v.r.size(); ++i) {
                const uint32_t c = v.r[i];
                uint32_t field;
                if (op == GLSLstd450PackHalf2x16) {
                    field = emit(Op::F2F16, c);
                } else if (op == GLSLstd450PackUnorm2x16 || op == GLSLstd450PackUnorm4x8) {
                    // round(clamp(c, 0, +1) * (2^bits - 1))
                    const float scale = bits == 16 ? 65535.0f : 255.0f;
                    field = emit(Op::F2U, emit(Op::FRNDE, fmul(emit(Op::FSAT, c), kf(scale))));
                } else {
                    // round(clamp(c, -1, +1) * (2^(bits-1) - 1)), two's complement
                    const float scale = bits == 16 ? 32767.0f : 127.0f;
                    uint32_t cl = emit(Op::FMIN, emit(Op::FMAX, c, kf(-1)), kf(1));
                    field = emit(Op::AND, emit(Op::F2I, emit(Op::FRNDE, fmul(cl, kf(scale)))),
                                 k((1u << bits) - 1));
                }
                if (i) field = emit(Op::SHL, field, k(uint32_t(i) * bits));
                acc = acc == kNone ? field : emit(Op::OR, acc, field);
            }
            return Val{{acc}};
        }
        case GLSLstd450UnpackUnorm2x16:
        case GLSLstd450UnpackSnorm2x16:
        case GLSLstd450UnpackUnorm4x8:
        case GLSLstd450UnpackSnorm4x8:
        case GLSLstd450UnpackHalf2x16: {
            const uint32_t p = scalar(in.operand(4));
            const bool four = op == GLSLstd450UnpackUnorm4x8 || op == GLSLstd450UnpackSnorm4x8;
            const uint32_t n = four ? 4 : 2, bits = 32 / n;
            Val v;
            for (uint32_t i = 0; i < n; ++i) {
                const uint32_t at = k(i * bits), width = k(bits);
                if (op == GLSLstd450UnpackHalf2x16) {
                    v.r.push_back(emit(Op::F162F, emit(Op::BFEU, p, at, width)));
                } else if (op == GLSLstd450UnpackUnorm2x16 || op == GLSLstd450UnpackUnorm4x8) {
                    // f / (2^bits - 1), as f times the rounded reciprocal
                    const float scale = bits == 16 ? 65535.0f : 255.0f;
                    v.r.push_back(
                        fmul(emit(Op::U2F, emit(Op::BFEU, p, at, width)), kf(1.0f / scale)));
                } else {
                    // clamp(f / (2^(bits-1) - 1), -1, +1)
                    const float scale = bits == 16 ? 32767.0f : 127.0f;
                    uint32_t f =
                        fmul(emit(Op::I2F, emit(Op::BFES, p, at, width)), kf(1.0f / scale));
                    v.r.push_back(emit(Op::FMIN, emit(Op::FMAX, f, kf(-1)), kf(1)));
                }
            }
            return v;
        }
        case GLSLstd450Length: {
            const Val& x = a(0);
            if (x.r.size() == 1) return Val{{emit(Op::FABS, x.r[0])}};
            return Val{{emit(Op::SQRT, dot(x.r, x.r))}};
        }
        case GLSLstd450Distance: {
            Val d = cw2(Op::FSUB, a(0), a(1));
            if (d.r.size() == 1) return Val{{emit(Op::FABS, d.r[0])}};
            return Val{{emit(Op::SQRT, dot(d.r, d.r))}};
        }
        case GLSLstd450Cross: {
            const Val& x = a(0);
            const Val& y = a(1);
            Val v;
            v.r.push_back(fsub(fmul(x.r[1], y.r[2]), fmul(x.r[2], y.r[1])));
            v.r.push_back(fsub(fmul(x.r[2], y.r[0]), fmul(x.r[0], y.r[2])));
            v.r.push_back(fsub(fmul(x.r[0], y.r[1]), fmul(x.r[1], y.r[0])));
            return v;
        }
        case GLSLstd450Normalize: {
            const Val& x = a(0);
            uint32_t inv = emit(Op::RSQ, dot(x.r, x.r));
            Val v;
            for (uint32_t r : x.r) v.r.push_back(fmul(r, inv));
            return v;
        }
        case GLSLstd450FaceForward: {
            const Val& n = a(0);
            uint32_t d = dot(a(2).r, a(1).r);
            uint32_t c = emit(Op::FLT, d, kf(0));
            Val v;
            for (uint32_t r : n.r) v.r.push_back(sel(c, r, emit(Op::FNEG, r)));
            return v;
        }
        case GLSLstd450Reflect: {
            const Val& i = a(0);
            const Val& n = a(1);
            uint32_t f = fmul(dot(n.r, i.r), kf(-2.0f));
            Val v;
            for (size_t c = 0; c < i.r.size(); ++c) v.r.push_back(fmad(f, n.r[c], i.r[c]));
            return v;
        }
        case GLSLstd450Refract: {
            const Val& i = a(0);
            const Val& n = a(1);
            uint32_t eta = scalar(in.operand(6));
            uint32_t d = dot(n.r, i.r);
            // k = 1 - eta^2 * (1 - d^2)
            uint32_t kk = fsub(kf(1), fmul(fmul(eta, eta), fsub(kf(1), fmul(d, d))));
            uint32_t neg = emit(Op::FLT, kk, kf(0));
            uint32_t f = fmad(eta, d, emit(Op::SQRT, emit(Op::FMAX, kk, kf(0))));
            Val v;
            for (size_t c = 0; c < i.r.size(); ++c)
                v.r.push_back(sel(neg, kf(0), fsub(fmul(eta, i.r[c]), fmul(f, n.r[c]))));
            return v;
        }
        default:
            break;
    }
    unsupported(fmt::format("GLSL.std.450 instruction {}", op));
}

}  // namespace gpusim::shader::lowering
