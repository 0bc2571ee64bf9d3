// The instructions: component-wise ones from a table, the rest (composites, conversions,
// derivatives, ...) one by one.

#include <algorithm>
#include <cmath>

#include "shader/lowering.hpp"

namespace gpusim::shader::lowering {

namespace {

// The instructions that are one ISA operation per component (a scalar
// operand applies to every component): SPIR-V opcode, ISA op, operands,
// and whether the two operands swap (a > b is b < a).
struct ComponentWise {
    spv::Op spv;
    Op isa;
    uint8_t operands;
    bool swapped;
};
constexpr ComponentWise kComponentWise[] = {
    {spv::OpFAdd, Op::FADD, 2, false},
    {spv::OpFSub, Op::FSUB, 2, false},
    {spv::OpFMul, Op::FMUL, 2, false},
    {spv::OpFNegate, Op::FNEG, 1, false},
    {spv::OpIAdd, Op::IADD, 2, false},
    {spv::OpISub, Op::ISUB, 2, false},
    {spv::OpIMul, Op::IMUL, 2, false},
    {spv::OpSDiv, Op::IDIV, 2, false},
    {spv::OpUDiv, Op::UDIV, 2, false},
    {spv::OpSRem, Op::IREM, 2, false},
    {spv::OpSMod, Op::IMOD, 2, false},
    {spv::OpUMod, Op::UMOD, 2, false},
    {spv::OpSNegate, Op::INEG, 1, false},
    {spv::OpNot, Op::NOT, 1, false},
    {spv::OpBitwiseAnd, Op::AND, 2, false},
    {spv::OpBitwiseOr, Op::OR, 2, false},
    {spv::OpBitwiseXor, Op::XOR, 2, false},
    {spv::OpShiftLeftLogical, Op::SHL, 2, false},
    {spv::OpShiftRightLogical, Op::SHR, 2, false},
    {spv::OpShiftRightArithmetic, Op::ASR, 2, false},
    {spv::OpLogicalAnd, Op::AND, 2, false},
    {spv::OpLogicalOr, Op::OR, 2, false},
    {spv::OpLogicalNot, Op::NOT, 1, false},
    {spv::OpLogicalEqual, Op::IEQ, 2, false},
    {spv::OpLogicalNotEqual, Op::INE, 2, false},
    {spv::OpIEqual, Op::IEQ, 2, false},
    {spv::OpINotEqual, Op::INE, 2, false},
    {spv::OpSLessThan, Op::ILT, 2, false},
    {spv::OpSLessThanEqual, Op::ILE, 2, false},
    {spv::OpSGreaterThan, Op::ILT, 2, true},
    {spv::OpSGreaterThanEqual, Op::ILE, 2, true},
    {spv::OpULessThan, Op::ULT, 2, false},
    {spv::OpULessThanEqual, Op::ULE, 2, false},
    {spv::OpUGreaterThan, Op::ULT, 2, true},
    {spv::OpUGreaterThanEqual, Op::ULE, 2, true},
    {spv::OpFOrdEqual, Op::FEQ, 2, false},
    {spv::OpFOrdLessThan, Op::FLT, 2, false},
    {spv::OpFOrdLessThanEqual, Op::FLE, 2, false},
    {spv::OpFOrdGreaterThan, Op::FGT, 2, false},
    {spv::OpFOrdGreaterThanEqual, Op::FGE, 2, false},
    {spv::OpFUnordNotEqual, Op::FNE, 2, false},
    {spv::OpIsNan, Op::FISNAN, 1, false},
    {spv::OpIsInf, Op::FISINF, 1, false},
    {spv::OpVectorTimesScalar, Op::FMUL, 2, false},
    {spv::OpMatrixTimesScalar, Op::FMUL, 2, false},
    {spv::OpConvertFToS, Op::F2I, 1, false},
    {spv::OpConvertFToU, Op::F2U, 1, false},
    {spv::OpConvertSToF, Op::I2F, 1, false},
    {spv::OpConvertUToF, Op::U2F, 1, false},
    {spv::OpBitCount, Op::BITCNT, 1, false},
    {spv::OpBitReverse, Op::BREV, 1, false},
    {spv::OpBitFieldUExtract, Op::BFEU, 3, false},
    {spv::OpBitFieldSExtract, Op::BFES, 3, false},
};

const ComponentWise* component_wise(spv::Op op) {
    for (const ComponentWise& c : kComponentWise)
        if (c.spv == op) return &c;
    return nullptr;
}

}  // namespace

Val Lowering::cw1(Op op, const Val& a) {
    Val out;
    for (uint32_t r : a.r) out.r.push_back(emit(op, r));
    return out;
}

Val Lowering::cw2(Op op, const Val& a, const Val& b) {
    Val out;
    for (size_t i = 0; i < a.r.size(); ++i)
        out.r.push_back(emit(op, a.r[i], b.r.size() == 1 ? b.r[0] : b.r.at(i)));
    return out;
}

Val Lowering::cw3(Op op, const Val& a, const Val& b, const Val& c) {
    Val out;
    for (size_t i = 0; i < a.r.size(); ++i)
        out.r.push_back(emit(op, a.r[i], b.r.size() == 1 ? b.r[0] : b.r.at(i),
                             c.r.size() == 1 ? c.r[0] : c.r.at(i)));
    return out;
}

uint32_t Lowering::dot(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
    uint32_t acc = fmul(a.at(0), b.at(0));
    for (size_t i = 1; i < a.size(); ++i) acc = fmad(a[i], b.at(i), acc);
    return acc;
}

// Scalar offset of a composite member path (OpCompositeExtract/Insert).
std::pair<uint32_t, uint32_t> Lowering::composite_path(uint32_t type, const Inst& in,
                                                       uint32_t first) {
    uint32_t off = 0;
    for (uint32_t i = first; i < in.num_operands(); ++i) {
        const uint32_t idx = in.operand(i);
        const spirv::Type& t = m.type(type);
        if (t.op == spv::OpTypeStruct) {
            for (uint32_t j = 0; j < idx; ++j) off += ncomp(t.members[j]);
            type = t.members.at(idx);
        } else {
            off += idx * ncomp(t.elem);
            type = t.elem;
        }
    }
    return {off, type};
}

void Lowering::body(const spirv::Block& b) {
    for (size_t i = 0; i + 1 < b.insts.size(); ++i) {
        cur = &b.insts[i];
        instruction(b.insts[i]);
    }
}

void Lowering::instruction(const Inst& in) {
    using namespace spv;
    auto rt = [&] { return in.operand(0); };
    auto rid = [&] { return in.operand(1); };
    auto arg = [&](uint32_t i) -> const Val& { return value(in.operand(2 + i)); };
    auto result = [&](Val v) { set(rid(), std::move(v)); };
    if (const ComponentWise* c = component_wise(in.op)) {
        const Val& a = arg(0);
        if (c->operands == 1) return result(cw1(c->isa, a));
        if (c->operands == 3) return result(cw3(c->isa, a, arg(1), arg(2)));
        return result(c->swapped ? cw2_swapped(c->isa, a, arg(1)) : cw2(c->isa, a, arg(1)));
    }
    switch (in.op) {
        case OpPhi:
            return;  // handled on the incoming edges
        case OpControlBarrier:
        case OpMemoryBarrier:
            // Every invocation of a patch runs in one warp, in lockstep, and
            // patch memory is written in program order: barrier() has
            // nothing left to order. GLSL allows it only in a control
            // shader's main, outside control flow.
            if (stage == Stage::TessControl) return;
            unsupported("a barrier outside a tessellation control shader");
        case OpVariable:
            return;
        case OpEmitVertex:
        case OpEndPrimitive:
        case OpEmitStreamVertex:
        case OpEndStreamPrimitive: {
            // GLSL 4.60 §8.14: the outputs' current values become a vertex
            // of the stream; EndPrimitive ends the strip.
            VInstr v;
            v.op = in.op == OpEmitVertex || in.op == OpEmitStreamVertex ? Op::EMIT : Op::CUT;
            if (in.op == OpEmitStreamVertex || in.op == OpEndStreamPrimitive) {
                auto stream = const_int(in.operand(0));
                if (!stream) unsupported("a geometry stream chosen at run time");
                v.imm = *stream;
            }
            code.push_back(v);
            return;
        }
        case OpUndef: {
            Val v;
            for (uint32_t i = 0; i < ncomp(rt()); ++i) v.r.push_back(k(0));
            return result(v);
        }
        case OpLoad: {
            const uint32_t p = in.operand(2);
            if (auto s = samplers_by_ptr.find(p); s != samplers_by_ptr.end()) {
                samplers[rid()] = s->second;
                return;
            }
            if (auto v = vars.find(p); v != vars.end() && v->second.kind == Var::Sampler) {
                samplers[rid()] = SamplerRef{v->second.slot, m.type(v->second.pointee).elem};
                return;
            }
            return result(load(pointer(p), rt()));
        }
        case OpStore:
            store(pointer(in.operand(0)), value(in.operand(1)));
            return;
        case OpCopyMemory: {
            Ptr dst = pointer(in.operand(0)), src = pointer(in.operand(1));
            store(dst, load(src, src.type));
            return;
        }
        case OpAccessChain:
        case OpInBoundsAccessChain:
            access_chain(in);
            return;
        case OpCopyObject:
            return result(arg(0));
        case OpBitcast:
        case OpFConvert:
        case OpSConvert:
        case OpUConvert:
            return result(arg(0));
        case OpCompositeConstruct: {
            Val v;
            for (uint32_t i = 2; i < in.num_operands(); ++i) {
                const Val& part = value(in.operand(i));
                v.r.insert(v.r.end(), part.r.begin(), part.r.end());
            }
            return result(v);
        }
        case OpCompositeExtract: {
            const uint32_t comp = in.operand(2);
            auto [off, type] = composite_path(m.result_type(comp), in, 3);
            const Val& c = value(comp);
            Val v;
            v.r.assign(c.r.begin() + off, c.r.begin() + off + ncomp(type));
            return result(v);
        }
        case OpCompositeInsert: {
            const Val& obj = value(in.operand(2));
            const uint32_t comp = in.operand(3);
            auto [off, type] = composite_path(m.result_type(comp), in, 4);
            Val v = value(comp);
            for (size_t i = 0; i < obj.r.size(); ++i) v.r.at(off + i) = obj.r[i];
            return result(v);
        }
        case OpVectorShuffle: {
            const Val& a = arg(0);
            const Val& bb = arg(1);
            Val v;
            for (uint32_t i = 4; i < in.num_operands(); ++i) {
                uint32_t c = in.operand(i);
                if (c == 0xffffffffu)
                    v.r.push_back(k(0));
                else
                    v.r.push_back(c < a.r.size() ? a.r[c] : bb.r.at(c - a.r.size()));
            }
            return result(v);
        }
        case OpVectorExtractDynamic: {
            const Val& vec = arg(0);
            const uint32_t idx = scalar(in.operand(3));
            uint32_t r = vec.r[0];
            for (uint32_t i = 1; i < vec.r.size(); ++i)
                r = sel(emit(Op::IEQ, idx, k(i)), vec.r[i], r);
            return result(Val{{r}});
        }
        case OpVectorInsertDynamic: {
            const Val& vec = arg(0);
            const uint32_t comp = scalar(in.operand(3));
            const uint32_t idx = scalar(in.operand(4));
            Val v;
            for (uint32_t i = 0; i < vec.r.size(); ++i)
                v.r.push_back(sel(emit(Op::IEQ, idx, k(i)), comp, vec.r[i]));
            return result(v);
        }
        case OpFDiv: {
            const Val& a = arg(0);
            const Val& d = arg(1);
            Val v;
            for (size_t i = 0; i < a.r.size(); ++i)
                v.r.push_back(fmul(a.r[i], emit(Op::RCP, d.r.at(i))));
            return result(v);
        }
        case OpFMod:
        case OpFRem: {
            // mod: x - y * floor(x / y); rem: x - y * trunc(x / y).
            const Val& a = arg(0);
            const Val& d = arg(1);
            Val v;
            for (size_t i = 0; i < a.r.size(); ++i) {
                uint32_t q = fmul(a.r[i], emit(Op::RCP, d.r.at(i)));
                q = emit(in.op == OpFMod ? Op::FFLOOR : Op::FTRUNC, q);
                v.r.push_back(fsub(a.r[i], fmul(d.r[i], q)));
            }
            return result(v);
        }
        case OpSelect: {
            const Val& c = arg(0);
            const Val& a = arg(1);
            const Val& bb = arg(2);
            Val v;
            for (size_t i = 0; i < a.r.size(); ++i)
                v.r.push_back(sel(c.r.size() == 1 ? c.r[0] : c.r.at(i), a.r[i], bb.r.at(i)));
            return result(v);
        }
        case OpBitFieldInsert: {
            // GLSL 4.60 §8.8: bits [offset, offset + bits - 1] of base
            // replaced by the low bits of insert.
            const Val& base = arg(0);
            const Val& ins = arg(1);
            const uint32_t off = scalar(in.operand(4)), bits = scalar(in.operand(5));
            const uint32_t mask = emit(Op::BFM, off, bits);
            Val v;
            for (size_t i = 0; i < base.r.size(); ++i)
                v.r.push_back(emit(Op::OR, emit(Op::AND, base.r[i], emit(Op::NOT, mask)),
                                   emit(Op::AND, emit(Op::SHL, ins.r.at(i), off), mask)));
            return result(v);
        }
        case OpIAddCarry:
        case OpISubBorrow: {
            // A struct of the wrapped result and the carry (borrow), 1 or 0.
            const Val& a = arg(0);
            const Val& b = arg(1);
            Val v, carry;
            for (size_t i = 0; i < a.r.size(); ++i) {
                const uint32_t x = a.r[i], y = b.r.at(i);
                const uint32_t r = emit(in.op == OpIAddCarry ? Op::IADD : Op::ISUB, x, y);
                v.r.push_back(r);
                carry.r.push_back(
                    emit(Op::AND, in.op == OpIAddCarry ? emit(Op::ULT, r, x) : emit(Op::ULT, x, y),
                         k(1)));
            }
            v.r.insert(v.r.end(), carry.r.begin(), carry.r.end());
            return result(v);
        }
        case OpUMulExtended:
        case OpSMulExtended: {
            // A struct of the low and the high 32 bits of the 64-bit product.
            Val v = cw2(Op::IMUL, arg(0), arg(1));
            const Val hi = cw2(in.op == OpUMulExtended ? Op::UMULHI : Op::IMULHI, arg(0), arg(1));
            v.r.insert(v.r.end(), hi.r.begin(), hi.r.end());
            return result(v);
        }
        case OpFOrdNotEqual:
            return result(cw2(Op::OR, cw2(Op::FLT, arg(0), arg(1)), cw2(Op::FGT, arg(0), arg(1))));
        case OpFUnordEqual:
            return result(
                cw2(Op::OR, cw2(Op::FEQ, arg(0), arg(1)), cw2(Op::FUNORD, arg(0), arg(1))));
        case OpFUnordLessThan:
            return result(nots(cw2(Op::FGE, arg(0), arg(1))));
        case OpFUnordLessThanEqual:
            return result(nots(cw2(Op::FGT, arg(0), arg(1))));
        case OpFUnordGreaterThan:
            return result(nots(cw2(Op::FLE, arg(0), arg(1))));
        case OpFUnordGreaterThanEqual:
            return result(nots(cw2(Op::FLT, arg(0), arg(1))));
        case OpAny:
        case OpAll: {
            const Val& a = arg(0);
            uint32_t r = a.r[0];
            for (size_t i = 1; i < a.r.size(); ++i)
                r = emit(in.op == OpAny ? Op::OR : Op::AND, r, a.r[i]);
            return result(Val{{r}});
        }
        case OpDot:
            return result(Val{{dot(arg(0).r, arg(1).r)}});
        case OpMatrixTimesVector: {
            const Val& mat = arg(0);
            const Val& vec = arg(1);
            const uint32_t cols = static_cast<uint32_t>(vec.r.size());
            const uint32_t rows = static_cast<uint32_t>(mat.r.size()) / cols;
            Val v;
            for (uint32_t r = 0; r < rows; ++r) {
                uint32_t acc = fmul(mat.r[r], vec.r[0]);
                for (uint32_t c = 1; c < cols; ++c) acc = fmad(mat.r[c * rows + r], vec.r[c], acc);
                v.r.push_back(acc);
            }
            return result(v);
        }
        case OpVectorTimesMatrix: {
            const Val& vec = arg(0);
            const Val& mat = arg(1);
            const uint32_t rows = static_cast<uint32_t>(vec.r.size());
            const uint32_t cols = static_cast<uint32_t>(mat.r.size()) / rows;
            Val v;
            for (uint32_t c = 0; c < cols; ++c) v.r.push_back(dot(vec.r, column(mat, c, rows)));
            return result(v);
        }
        case OpMatrixTimesMatrix: {
            const Val& a = arg(0);
            const Val& bm = arg(1);
            const spirv::Type& ta = m.type(m.result_type(in.operand(2)));
            const uint32_t rows = m.type(ta.elem).count;
            const uint32_t inner = ta.count;
            const uint32_t cols = static_cast<uint32_t>(bm.r.size()) / inner;
            Val v;
            for (uint32_t c = 0; c < cols; ++c) {
                for (uint32_t r = 0; r < rows; ++r) {
                    uint32_t acc = fmul(a.r[r], bm.r[c * inner]);
                    for (uint32_t j = 1; j < inner; ++j)
                        acc = fmad(a.r[j * rows + r], bm.r[c * inner + j], acc);
                    v.r.push_back(acc);
                }
            }
            return result(v);
        }
        case OpOuterProduct: {
            const Val& a = arg(0);
            const Val& bb = arg(1);
            Val v;
            for (uint32_t c = 0; c < bb.r.size(); ++c)
                for (uint32_t r = 0; r < a.r.size(); ++r) v.r.push_back(fmul(a.r[r], bb.r[c]));
            return result(v);
        }
        case OpTranspose: {
            const Val& a = arg(0);
            const spirv::Type& t = m.type(m.result_type(in.operand(2)));
            const uint32_t cols = t.count, rows = m.type(t.elem).count;
            Val v;
            for (uint32_t r = 0; r < rows; ++r)
                for (uint32_t c = 0; c < cols; ++c) v.r.push_back(a.r[c * rows + r]);
            return result(v);
        }
        case OpDPdx:
        case OpDPdxCoarse:
            prog.uses_derivatives = true;
            return result(cw1(Op::DDX, arg(0)));
        case OpDPdy:
        case OpDPdyCoarse:
            prog.uses_derivatives = true;
            return result(cw1(Op::DDY, arg(0)));
        case OpDPdxFine: {
            prog.uses_derivatives = true;
            Val v;
            for (uint32_t r : arg(0).r)
                v.r.push_back(emit(Op::DDX, r, kNone, kNone, isa::kDerivFine));
            return result(v);
        }
        case OpDPdyFine: {
            prog.uses_derivatives = true;
            Val v;
            for (uint32_t r : arg(0).r)
                v.r.push_back(emit(Op::DDY, r, kNone, kNone, isa::kDerivFine));
            return result(v);
        }
        case OpFwidth:
        case OpFwidthCoarse:
        case OpFwidthFine: {
            prog.uses_derivatives = true;
            const uint8_t f = in.op == OpFwidthFine ? isa::kDerivFine : 0;
            Val v;
            for (uint32_t r : arg(0).r)
                v.r.push_back(fadd(emit(Op::FABS, emit(Op::DDX, r, kNone, kNone, f)),
                                   emit(Op::FABS, emit(Op::DDY, r, kNone, kNone, f))));
            return result(v);
        }
        case OpDemoteToHelperInvocation:
            control(Op::KILL, ktrue());
            prog.discards = true;
            return;
        case OpSampledImage:
            samplers[rid()] = sampler_of(in.operand(2));
            return;
        case OpImage:
            samplers[rid()] = sampler_of(in.operand(2));
            return;
        case OpImageSampleImplicitLod:
        case OpImageSampleExplicitLod:
        case OpImageSampleDrefImplicitLod:
        case OpImageSampleDrefExplicitLod:
        case OpImageSampleProjImplicitLod:
        case OpImageSampleProjExplicitLod:
        case OpImageSampleProjDrefImplicitLod:
        case OpImageSampleProjDrefExplicitLod:
        case OpImageFetch:
        case OpImageQueryLod:
        case OpImageGather:
        case OpImageDrefGather:
            return result(texture(in));
        case OpImageQuerySizeLod:
        case OpImageQuerySize:
        case OpImageQueryLevels:
            return result(texture_size(in));
        case OpExtInst: {
            if (in.operand(2) != m.glsl_std_450())
                unsupported("an extended instruction set other than GLSL.std.450");
            return result(glsl(in));
        }
        case OpFunctionCall:
            unsupported("a function call the optimizer did not inline");
        default:
            unsupported(fmt::format("SPIR-V instruction {}", int(in.op)));
    }
}

}  // namespace gpusim::shader::lowering
