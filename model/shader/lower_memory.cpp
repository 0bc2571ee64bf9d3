// Pointers: access chains over registers, register arrays, uniform memory and patch memory, and
// their loads and stores.

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

#include "shader/lowering.hpp"

namespace gpusim::shader::lowering {

Ptr Lowering::pointer(uint32_t id) {
    auto it = ptrs.find(id);
    if (it != ptrs.end()) return it->second;
    auto v = vars.find(id);
    if (v == vars.end()) unsupported(fmt::format("pointer %{} ({})", id, m.name(id)));
    Ptr p;
    p.var = id;
    p.type = v->second.pointee;
    p.offset = v->second.base;
    p.matrix_stride = v->second.matrix_stride;
    return p;
}

void Lowering::access_chain(const Inst& in) {
    const uint32_t result = in.operand(1);
    const uint32_t base = in.operand(2);
    // Samplers: in arrays (of arrays) and structs, flattened in order into
    // consecutive slots; constant indices select a slot, and a dynamically
    // uniform one (GLSL 4.60 §4.1.7) is scaled into the index register the
    // texture unit adds to the first slot it may reach.
    if (auto v = vars.find(base); v != vars.end() && v->second.kind == Var::Sampler) {
        uint32_t type = v->second.pointee, konst = 0, dyn = kNone;
        for (uint32_t i = 3; i < in.num_operands(); ++i) {
            const spirv::Type& t = m.type(type);
            if (t.op == spv::OpTypeArray) {
                if (t.count == 0) unsupported("a sampler array of unknown length");
                const uint32_t stride = sampler_slots(t.elem);
                if (auto ci = const_int(in.operand(i))) {
                    konst += uint32_t(*ci) * stride;
                } else {
                    const uint32_t idx = scalar(in.operand(i));
                    const uint32_t scaled = stride == 1 ? idx : emit(Op::IMUL, idx, k(stride));
                    dyn = dyn == kNone ? scaled : emit(Op::IADD, dyn, scaled);
                }
                type = t.elem;
            } else if (t.op == spv::OpTypeStruct) {
                const auto member = const_int(in.operand(i));
                if (!member || *member < 0 || size_t(*member) >= t.members.size())
                    unsupported("a struct member chosen at run time");
                for (int64_t j = 0; j < *member; ++j) konst += sampler_slots(t.members[size_t(j)]);
                type = t.members[size_t(*member)];
            } else {
                unsupported("an index into a sampler");
            }
        }
        if (m.type(type).op != spv::OpTypeSampledImage)
            unsupported("a pointer to part of a sampler aggregate other than one sampler");
        const uint32_t first = v->second.slot + konst;
        samplers_by_ptr[result] = dyn == kNone
                                      ? SamplerRef{first, m.type(type).elem}
                                      : SamplerRef{first, m.type(type).elem, dyn,
                                                   sampler_slots(v->second.pointee) - konst};
        return;
    }
    Ptr p = pointer(base);
    const Var& var = vars.at(p.var);
    if (var.kind == Var::PatchIn || var.kind == Var::PatchOut) {
        patch_chain(in, p, var);
        ptrs[result] = p;
        return;
    }
    const bool bytes = var.kind == Var::Uniform;
    uint32_t first = 3;
    if (bytes && var.block && p.type == var.pointee && m.type(p.type).op == spv::OpTypeArray) {
        // The indices into an array of blocks choose the element (row-major
        // over its dimensions); the ones after it walk the block.
        uint32_t elems = 1, dims = 0;
        for (uint32_t t = p.type; m.type(t).op == spv::OpTypeArray; t = m.type(t).elem) {
            elems *= m.type(t).count;
            ++dims;
        }
        uint32_t dyn = kNone;
        for (uint32_t d = 0; d < dims && first < in.num_operands(); ++d, ++first) {
            const spirv::Type& t = m.type(p.type);
            elems /= t.count;
            if (auto ci = const_int(in.operand(first))) {
                p.block_elem += *ci * elems;
            } else {
                const uint32_t scaled = elems == 1
                                            ? scalar(in.operand(first))
                                            : emit(Op::IMUL, scalar(in.operand(first)), k(elems));
                dyn = dyn == kNone ? scaled : emit(Op::IADD, dyn, scaled);
            }
            p.type = t.elem;
        }
        p.block_reg = dyn;
    }
    for (uint32_t i = first; i < in.num_operands(); ++i) {
        const uint32_t idx_id = in.operand(i);
        const spirv::Type& t = m.type(p.type);
        auto ci = const_int(idx_id);
        if (t.op == spv::OpTypeStruct) {
            if (!ci) unsupported("a struct member chosen at run time");
            if (*ci >= t.members.size()) fail("{}: struct member {} out of range", name, *ci);
            if (bytes) {
                const auto& md = m.member_decorations(p.type, *ci);
                if (!md.offset) unsupported("a uniform struct member without an Offset");
                p.offset += *md.offset;
                if (md.matrix_stride) p.matrix_stride = *md.matrix_stride;
                p.row_major = md.row_major;
                p.vector_stride = 4;
            } else {
                for (uint32_t j = 0; j < *ci; ++j) p.offset += ncomp(t.members[j]);
            }
            p.type = t.members[*ci];
            continue;
        }
        uint32_t elem = t.elem, stride;
        if (t.op == spv::OpTypeVector || t.op == spv::OpTypeMatrix || t.op == spv::OpTypeArray ||
            t.op == spv::OpTypeRuntimeArray) {
            if (bytes) {
                if (t.op == spv::OpTypeVector) {
                    stride = p.vector_stride;
                } else if (t.op == spv::OpTypeMatrix) {
                    // A row-major matrix's column c starts c components in,
                    // its components a row (matrix_stride) apart.
                    stride = p.row_major ? 4 : p.matrix_stride;
                    if (p.row_major) p.vector_stride = p.matrix_stride;
                } else if (var.loose) {
                    stride = var.array_stride;
                } else {
                    auto as = m.decorations(p.type).array_stride;
                    if (!as) unsupported("a uniform array without an ArrayStride");
                    stride = *as;
                }
            } else {
                stride = ncomp(elem);
            }
        } else {
            unsupported(fmt::format("access chain into type op {}", int(t.op)));
        }
        if (ci)
            p.offset += *ci * stride;
        else
            p.dyn.emplace_back(scalar(idx_id), stride);
        p.type = elem;
    }
    ptrs[result] = p;
}

uint32_t Lowering::builtin_slot(spv::BuiltIn b) {
    if (b == spv::BuiltInPosition) return isa::kPatchPositionSlot;
    if (b == spv::BuiltInPointSize) return isa::kPatchPointSizeSlot;
    if (b == spv::BuiltInClipDistance) return isa::kPatchClipDistanceSlot;
    return UINT32_MAX;
}

void Lowering::patch_chain(const Inst& in, Ptr& p, const Var& var) {
    for (uint32_t i = 3; i < in.num_operands(); ++i) {
        const uint32_t idx_id = in.operand(i);
        const spirv::Type& t = m.type(p.type);
        auto ci = const_int(idx_id);
        uint32_t stride = 1;
        if (t.op == spv::OpTypeStruct) {
            if (!ci || *ci >= t.members.size())
                unsupported("a gl_PerVertex member chosen at run time");
            const auto& md = m.member_decorations(p.type, *ci);
            if (!md.builtin) {
                // A user block's or struct's member: its locations after the first's.
                p.offset += member_slot(p.type, *ci, var);
                p.type = t.members[*ci];
                continue;
            }
            const uint32_t slot = builtin_slot(*md.builtin);
            if (slot == UINT32_MAX)
                unsupported(fmt::format("gl_PerVertex member {} in a tessellation stage",
                                        m.member_name(p.type, *ci)));
            p.offset += slot;
            p.packed = *md.builtin == spv::BuiltInClipDistance;
            p.type = t.members[*ci];
            continue;
        }
        if (t.op == spv::OpTypeArray && var.per_vertex && p.type == var.pointee)
            stride = isa::kPatchVertexDwords;
        else if (t.op == spv::OpTypeArray)
            stride = patch_stride(t.elem, var, p.packed);
        else if (t.op == spv::OpTypeMatrix)
            stride = 4;
        else if (t.op == spv::OpTypeVector)
            stride = 1;
        else
            unsupported(fmt::format("access chain into type op {}", int(t.op)));
        if (ci)
            p.offset += *ci * stride;
        else
            p.dyn.emplace_back(scalar(idx_id), stride);
        p.type = t.elem;
    }
}

// Dwords from a user struct's or block's start to member i's in patch
// memory: its locations after the first member's. A block member's own
// Location is absolute, so the variable's own is taken off it.
uint32_t Lowering::member_slot(uint32_t struct_type, uint32_t i, const Var& var) {
    const spirv::Type& top = m.type(var.pointee);
    const bool outer = struct_type == var.pointee ||
                       (var.per_vertex && top.op == spv::OpTypeArray && struct_type == top.elem);
    const uint32_t first = outer ? var.location : 0;
    return (member_locations(struct_type, first).at(i) - first) * 4;
}

// The patch-memory dword of every scalar of a value of `type` at `base`
// (UINT32_MAX for gl_PerVertex members that have no place there).
void Lowering::patch_offsets(uint32_t type, uint32_t base, const Var& var, bool vertex_level,
                             std::vector<uint32_t>& out, bool packed) {
    const spirv::Type& t = m.type(type);
    switch (t.op) {
        case spv::OpTypeBool:
        case spv::OpTypeInt:
        case spv::OpTypeFloat:
            out.push_back(base);
            return;
        case spv::OpTypeVector:
            for (uint32_t i = 0; i < t.count; ++i) out.push_back(base + i);
            return;
        case spv::OpTypeMatrix:
            for (uint32_t c = 0; c < t.count; ++c)
                patch_offsets(t.elem, base + 4 * c, var, false, out, packed);
            return;
        case spv::OpTypeArray: {
            const uint32_t stride =
                vertex_level ? isa::kPatchVertexDwords : patch_stride(t.elem, var, packed);
            for (uint32_t e = 0; e < t.count; ++e)
                patch_offsets(t.elem, base + e * stride, var, false, out, packed);
            return;
        }
        case spv::OpTypeStruct: {
            for (uint32_t i = 0; i < t.members.size(); ++i) {
                const auto& md = m.member_decorations(type, i);
                if (!md.builtin) {
                    patch_offsets(t.members[i], base + member_slot(type, i, var), var, false, out);
                    continue;
                }
                const uint32_t slot = builtin_slot(*md.builtin);
                if (slot == UINT32_MAX)
                    out.insert(out.end(), ncomp(t.members[i]), UINT32_MAX);
                else
                    patch_offsets(t.members[i], base + slot, var, false, out,
                                  *md.builtin == spv::BuiltInClipDistance);
            }
            return;
        }
        default:
            unsupported("a tessellation input or output of this type");
    }
}

// The dynamic part of a pointer as one register (0 when there is none).
uint32_t Lowering::dynamic_index(const Ptr& p) {
    uint32_t sum = kNone;
    for (auto [reg, stride] : p.dyn) {
        uint32_t term = stride == 1 ? reg : emit(Op::IMUL, reg, k(stride));
        sum = sum == kNone ? term : emit(Op::IADD, sum, term);
    }
    return sum;
}

void Lowering::uniform_offsets(uint32_t type, uint32_t base, uint32_t mstride, bool row_major,
                               uint32_t vstride, std::vector<uint32_t>& out) {
    const spirv::Type& t = m.type(type);
    switch (t.op) {
        case spv::OpTypeBool:
        case spv::OpTypeInt:
        case spv::OpTypeFloat:
            out.push_back(base);
            return;
        case spv::OpTypeVector:
            for (uint32_t i = 0; i < t.count; ++i) out.push_back(base + vstride * i);
            return;
        case spv::OpTypeMatrix: {
            const uint32_t rows = m.type(t.elem).count;
            for (uint32_t c = 0; c < t.count; ++c)
                for (uint32_t r = 0; r < rows; ++r)
                    out.push_back(row_major ? base + r * mstride + 4 * c
                                            : base + c * mstride + 4 * r);
            return;
        }
        case spv::OpTypeArray: {
            auto as = m.decorations(type).array_stride;
            if (!as && loose_stride) as = loose_stride;
            if (!as) unsupported("a uniform array without an ArrayStride");
            for (uint32_t e = 0; e < t.count; ++e)
                uniform_offsets(t.elem, base + e * *as, mstride, row_major, vstride, out);
            return;
        }
        case spv::OpTypeStruct:
            for (uint32_t i = 0; i < t.members.size(); ++i) {
                const auto& md = m.member_decorations(type, i);
                uniform_offsets(t.members[i], base + md.offset.value_or(0),
                                md.matrix_stride.value_or(16), md.row_major, 4, out);
            }
            return;
        default:
            unsupported("a uniform of this type");
    }
}

Val Lowering::load(const Ptr& p, uint32_t result_type) {
    const Var& var = vars.at(p.var);
    loose_stride = var.loose ? var.array_stride : 0;
    const uint32_t n = ncomp(p.type);
    Val out;
    switch (var.kind) {
        case Var::Regs:
        case Var::Output:
        case Var::InputRegs: {
            // A constant index out of the array's bounds (GLSL 4.60 §5.11:
            // undefined behaviour) reads zero, as robust access does; it
            // must not stop the program.
            if (p.offset + n > var.regs.size()) {
                for (uint32_t i = 0; i < n; ++i) out.r.push_back(emit(Op::MOV, k(0)));
                return out;
            }
            if (!p.dyn.empty()) return load_selected(p, var, n);
            for (uint32_t i = 0; i < n; ++i)
                out.r.push_back(var.kind == Var::InputRegs
                                    ? var.regs.at(p.offset + i)
                                    : emit(Op::MOV, var.regs.at(p.offset + i)));
            return out;
        }
        case Var::RegArray: {
            uint32_t idx = dynamic_index(p);
            if (idx == kNone) idx = k(0);
            for (uint32_t i = 0; i < n; ++i) {
                VInstr in;
                in.op = Op::LDR;
                in.dst = vreg();
                in.src = {idx, kNone, kNone};
                in.array = var.array;
                in.imm = p.offset + i;
                code.push_back(in);
                out.r.push_back(in.dst);
            }
            return out;
        }
        case Var::Uniform: {
            std::vector<uint32_t> offs;
            uniform_offsets(p.type, p.offset, p.matrix_stride, p.row_major, p.vector_stride, offs);
            uint32_t idx = dynamic_index(p);
            const bool is_bool = m.is_bool_type(result_type);
            for (uint32_t off : offs) {
                VInstr in;
                in.op = Op::LDU;
                in.dst = vreg();
                in.imm = off;
                in.flags = static_cast<uint8_t>((var.block + (var.block ? p.block_elem : 0)) << 1);
                if (idx != kNone) {
                    in.flags |= isa::kLduIndexed;
                    in.src[0] = idx;
                }
                if (p.block_reg != kNone) {
                    in.flags |= isa::kLduBlockIndexed;
                    in.src[1] = p.block_reg;
                }
                code.push_back(in);
                if (off < 0x7fff0000u && var.block == 0)
                    prog.uniform_bytes = std::max(prog.uniform_bytes, off + 4);
                out.r.push_back(is_bool ? emit(Op::INE, in.dst, k(0)) : in.dst);
            }
            return out;
        }
        case Var::InputInterp: {
            const uint32_t per_loc =
                var.packed ? 4 : per_location_components(vars.at(p.var).pointee);
            auto ipa = [&](uint32_t flat) {
                const bool structured = !var.slots.empty();
                const uint32_t slot = structured ? var.slots.at(flat)
                                                 : (var.location + flat / per_loc) * 4 +
                                                       var.component + flat % per_loc;
                VInstr in;
                in.op = ipa_at.op;
                in.dst = vreg();
                in.imm = slot;
                in.flags = (structured ? var.interps.at(flat) : var.interp) | ipa_at.flags;
                if (in.flags & isa::kInterpFlat) {
                    // A flat input has one value over the primitive.
                    in.op = Op::IPA;
                    in.flags = isa::kInterpFlat;
                } else {
                    in.src = {ipa_at.a, ipa_at.b, kNone};
                }
                if (in.op == Op::IPA && (in.flags & isa::kInterpCentroid))
                    prog.interpolates_at_centroid = true;
                if (in.op != Op::IPA) prog.interpolates_off_centre = true;
                code.push_back(in);
                return in.dst;
            };
            if (!p.dyn.empty()) {
                // Each element the index may choose, interpolated, then the
                // lane's own selected.
                const auto [idx, step, count] = selection(p, var);
                for (uint32_t i = 0; i < n; ++i) {
                    uint32_t r = ipa(p.offset + i);
                    for (uint32_t c = 1; c < count; ++c)
                        r = sel(emit(Op::IEQ, idx, k(c * step)), ipa(p.offset + c * step + i), r);
                    out.r.push_back(r);
                }
                return out;
            }
            for (uint32_t i = 0; i < n; ++i) out.r.push_back(ipa(p.offset + i));
            return out;
        }
        case Var::PatchIn:
        case Var::PatchOut: {
            std::vector<uint32_t> offs;
            patch_offsets(p.type, p.offset, var, var.per_vertex && p.type == var.pointee, offs,
                          p.packed);
            uint32_t idx = dynamic_index(p);
            if (idx == kNone) idx = k(0);
            for (uint32_t off : offs) {
                if (off == UINT32_MAX) {
                    out.r.push_back(k(0));
                    continue;
                }
                VInstr in;
                in.op = var.kind == Var::PatchIn ? Op::LDPI : Op::LDPO;
                in.dst = vreg();
                in.src = {idx, kNone, kNone};
                in.imm = off;
                code.push_back(in);
                out.r.push_back(in.dst);
            }
            return out;
        }
        case Var::Sampler:
            unsupported("loading a sampler as a value");
    }
    return out;
}

void Lowering::store(const Ptr& p, const Val& v) {
    Var& var = vars.at(p.var);
    switch (var.kind) {
        case Var::Regs:
        case Var::Output:
            // Out of bounds at a constant index: nothing is written.
            if (p.offset + v.r.size() > var.regs.size()) return;
            if (!p.dyn.empty()) {
                // Every element the index may choose keeps its value unless chosen.
                const auto [idx, step, count] = selection(p, var);
                for (uint32_t c = 0; c < count; ++c) {
                    const uint32_t hit = emit(Op::IEQ, idx, k(c * step));
                    for (size_t i = 0; i < v.r.size(); ++i) {
                        const uint32_t reg = var.regs.at(p.offset + c * step + i);
                        mov(reg, sel(hit, v.r[i], reg));
                    }
                }
            } else {
                for (size_t i = 0; i < v.r.size(); ++i) mov(var.regs.at(p.offset + i), v.r[i]);
            }
            if (var.kind == Var::Output && stage == Stage::Fragment) note_fragment_output(p.var);
            return;
        case Var::RegArray: {
            uint32_t idx = dynamic_index(p);
            if (idx == kNone) idx = k(0);
            for (size_t i = 0; i < v.r.size(); ++i) {
                VInstr in;
                in.op = Op::STR;
                in.src = {idx, v.r[i], kNone};
                in.array = var.array;
                in.imm = p.offset + static_cast<uint32_t>(i);
                code.push_back(in);
            }
            return;
        }
        case Var::PatchOut: {
            std::vector<uint32_t> offs;
            patch_offsets(p.type, p.offset, var, var.per_vertex && p.type == var.pointee, offs,
                          p.packed);
            uint32_t idx = dynamic_index(p);
            if (idx == kNone) idx = k(0);
            for (size_t i = 0; i < offs.size() && i < v.r.size(); ++i) {
                if (offs[i] == UINT32_MAX) continue;
                VInstr in;
                in.op = Op::STPO;
                in.src = {idx, v.r[i], kNone};
                in.imm = offs[i];
                code.push_back(in);
            }
            return;
        }
        default:
            unsupported("storing to an input or uniform");
    }
}

// A dynamically indexed access to a variable held in registers (an output
// array, a vertex input, or a fragment input): the index in scalars, the
// step between the places it can choose (the smallest stride), and how many
// there are within the variable. An index out of range chooses the first
// (GLSL: undefined).
std::tuple<uint32_t, uint32_t, uint32_t> Lowering::selection(const Ptr& p, const Var& var) {
    uint32_t step = 0;
    for (const auto& [reg, stride] : p.dyn) step = std::gcd(step, stride);
    step = std::max(1u, step);
    const uint32_t total =
        var.kind == Var::InputInterp ? ncomp(var.pointee) : uint32_t(var.regs.size());
    const uint32_t n = ncomp(p.type);
    const uint32_t room = total >= p.offset + n ? total - p.offset - n : 0;
    return {dynamic_index(p), step, room / step + 1};
}

Val Lowering::load_selected(const Ptr& p, const Var& var, uint32_t n) {
    const auto [idx, step, count] = selection(p, var);
    Val out;
    for (uint32_t i = 0; i < n; ++i) {
        uint32_t r = emit(Op::MOV, var.regs.at(p.offset + i));
        for (uint32_t c = 1; c < count; ++c)
            r = sel(emit(Op::IEQ, idx, k(c * step)), var.regs.at(p.offset + c * step + i), r);
        out.r.push_back(r);
    }
    return out;
}

void Lowering::note_fragment_output(uint32_t var) {
    const auto& d = m.decorations(var);
    if (d.builtin && *d.builtin == spv::BuiltInFragDepth) prog.writes_depth = true;
}

}  // namespace gpusim::shader::lowering
