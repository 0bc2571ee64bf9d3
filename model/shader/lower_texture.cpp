// Texture lookups and size queries: one TEX or TXS per lookup, its operands recorded for the
// texture unit.

#include <algorithm>
#include <cmath>

#include "shader/lowering.hpp"

namespace gpusim::shader::lowering {

SamplerRef Lowering::sampler_of(uint32_t id) {
    auto it = samplers.find(id);
    if (it == samplers.end()) unsupported(fmt::format("image operand %{}", id));
    return it->second;
}

Val Lowering::texture(const Inst& in) {
    using namespace spv;
    const SamplerRef s = sampler_of(in.operand(2));
    const spirv::Type& img = m.type(s.image_type);
    VTex t;
    t.op.slot = static_cast<uint8_t>(s.slot);
    t.op.slots = static_cast<uint8_t>(s.count);
    t.slot_index = s.index;
    switch (img.dim) {
        case Dim1D:
            // A 1D texture is a 2D one of height 1 (the driver stores it so):
            // its row is read at t = 0.5. A 1D array is a 2D array of such rows.
            t.op.dim = img.arrayed ? isa::TexOperands::D2Array : isa::TexOperands::D2;
            break;
        case Dim2D:
        case DimRect:  // the texture descriptor marks its coordinates unnormalized
            t.op.dim = img.arrayed ? isa::TexOperands::D2Array : isa::TexOperands::D2;
            break;
        case DimCube:
            t.op.dim = img.arrayed ? isa::TexOperands::CubeArray : isa::TexOperands::Cube;
            break;
        case Dim3D:
            t.op.dim = isa::TexOperands::D3;
            break;
        case DimBuffer:
            // A buffer texture (texelFetch(samplerBuffer, i)) is read as
            // texel (i, 0) of level 0 of a one-row texture laid out linearly
            // over the buffer's memory (the driver's descriptor).
            if (in.op != OpImageFetch) unsupported("a buffer texture read other than texelFetch");
            t.op.dim = isa::TexOperands::D2;
            break;
        default:
            unsupported(fmt::format("texture dimension {}", int(img.dim)));
    }
    const bool gather = in.op == OpImageGather || in.op == OpImageDrefGather;
    const bool dref = in.op == OpImageSampleDrefImplicitLod ||
                      in.op == OpImageSampleDrefExplicitLod ||
                      in.op == OpImageSampleProjDrefImplicitLod ||
                      in.op == OpImageSampleProjDrefExplicitLod || in.op == OpImageDrefGather;
    const bool proj =
        in.op == OpImageSampleProjImplicitLod || in.op == OpImageSampleProjExplicitLod ||
        in.op == OpImageSampleProjDrefImplicitLod || in.op == OpImageSampleProjDrefExplicitLod;
    const bool fetch = in.op == OpImageFetch;
    // textureQueryLod: the LOD an implicit lookup at these coordinates
    // would take, answered by the texture unit in place of a colour.
    if (in.op == OpImageQueryLod) t.op.query = isa::TexOperands::LodQuery;
    t.op.proj = proj;
    t.op.shadow = dref;
    uint32_t ncoords = t.op.dim == isa::TexOperands::D2          ? 2
                       : t.op.dim == isa::TexOperands::CubeArray ? 4
                                                                 : 3;
    if (proj) ++ncoords;
    const Val& coord = value(in.operand(3));
    if (img.dim == DimBuffer) {
        t.coord = {coord.r.at(0), k(0)};
    } else if (img.dim == Dim1D && img.arrayed) {
        // (s, layer): the row at t = 0.5 (texel row 0 for a fetch).
        if (coord.r.size() < 2) unsupported("texture coordinates with too few components");
        t.coord = {coord.r[0], fetch ? k(0) : kf(0.5f), coord.r[1]};
    } else if (img.dim == Dim1D) {
        // (s) or, projected, (s, q): t = 0.5, or 0.5 q before the division.
        const uint32_t s0 = coord.r.at(0);
        if (proj) {
            const uint32_t q = coord.r.back();
            t.coord = {s0, emit(Op::FMUL, q, kf(0.5f)), q};
        } else {
            t.coord = {s0, kf(0.5f)};
        }
    } else {
        if (coord.r.size() < ncoords) unsupported("texture coordinates with too few components");
        t.coord.assign(coord.r.begin(), coord.r.begin() + ncoords);
    }
    if (proj && coord.r.size() > ncoords && img.dim != Dim1D)
        t.coord.back() = coord.r.back();  // q is the last component
    uint32_t next = 4;
    uint32_t dref_reg = kNone;
    if (dref) dref_reg = scalar(in.operand(next++));
    if (in.op == OpImageGather) {
        // textureGather's component (GLSL 4.60 §8.9.4: a constant 0 to 3).
        auto comp = const_int(in.operand(next++));
        if (!comp || *comp > 3) unsupported("a textureGather component that is not a constant");
        t.op.component = static_cast<uint8_t>(*comp);
    }
    uint32_t mask = next < in.num_operands() ? in.operand(next++) : 0;
    t.op.lod = fetch ? isa::TexOperands::Fetch : isa::TexOperands::Implicit;
    uint32_t lodbias = kNone;
    std::vector<uint32_t> ddx, ddy;
    if (mask & ImageOperandsBiasMask) {
        lodbias = scalar(in.operand(next++));
        t.op.lod = isa::TexOperands::Bias;
    }
    if (mask & ImageOperandsLodMask) {
        lodbias = scalar(in.operand(next++));
        t.op.lod = fetch ? isa::TexOperands::Fetch : isa::TexOperands::Explicit;
    }
    if (mask & ImageOperandsGradMask) {
        ddx = value(in.operand(next++)).r;
        ddy = value(in.operand(next++)).r;
        t.op.lod = isa::TexOperands::Grad;
        if (img.dim == Dim1D) {  // t does not change
            ddx.push_back(k(0));
            ddy.push_back(k(0));
        }
    }
    if (mask & ImageOperandsConstOffsetMask) {
        const spirv::Constant* c = m.constant(in.operand(next++));
        if (!c) unsupported("a non-constant texel offset");
        for (size_t i = 0; i < c->scalars.size() && i < 3; ++i)
            t.op.offset[i] = static_cast<int8_t>(int32_t(c->scalars[i]));
    }
    std::vector<uint32_t> offset_regs;
    if (mask & ImageOperandsOffsetMask) {
        // ARB_gpu_shader5: an offset computed at run time, per lane.
        offset_regs = value(in.operand(next++)).r;
        t.op.dyn_offset = true;
    }
    if (mask & ImageOperandsConstOffsetsMask) {
        // textureGatherOffsets: one offset for each of the four texels.
        const spirv::Constant* c = m.constant(in.operand(next++));
        if (!c || c->scalars.size() < 8) unsupported("textureGatherOffsets' offsets");
        for (size_t i = 0; i < 4; ++i)
            for (size_t j = 0; j < 2; ++j)
                t.op.offsets4[i][j] = static_cast<int8_t>(int32_t(c->scalars[2 * i + j]));
        t.op.gather_offsets = true;
    }
    if (mask & ImageOperandsSampleMask) {
        // texelFetch(sampler2DMS, p, sample): the sample index takes the
        // level's place (a multisample texture has one level).
        if (!img.multisampled || !fetch)
            unsupported("a sample operand outside texelFetch of a multisample texture");
        lodbias = scalar(in.operand(next++));
    }
    if (mask & ~(ImageOperandsBiasMask | ImageOperandsLodMask | ImageOperandsGradMask |
                 ImageOperandsConstOffsetMask | ImageOperandsOffsetMask |
                 ImageOperandsConstOffsetsMask | ImageOperandsSampleMask))
        unsupported("texture operands other than bias, lod, grad, offsets and sample");
    if (fetch && lodbias == kNone) lodbias = k(0);
    if (gather) {
        // Texel gathering reads the base level (GL 4.6 §8.14.2): no LOD.
        t.op.query = isa::TexOperands::Gather;
        t.op.lod = isa::TexOperands::Explicit;
        lodbias = kf(0.0f);
    }
    if (lodbias != kNone) t.extra.push_back(lodbias);
    if (dref_reg != kNone) t.extra.push_back(dref_reg);
    t.extra.insert(t.extra.end(), ddx.begin(), ddx.end());
    t.extra.insert(t.extra.end(), ddy.begin(), ddy.end());
    t.extra.insert(t.extra.end(), offset_regs.begin(), offset_regs.end());
    if (t.op.lod == isa::TexOperands::Implicit || t.op.lod == isa::TexOperands::Bias)
        prog.uses_derivatives = true;
    Val out;
    for (int c = 0; c < 4; ++c) {
        t.dst[size_t(c)] = vreg();
        out.r.push_back(t.dst[size_t(c)]);
    }
    VInstr vi;
    vi.op = Op::TEX;
    vi.tex = static_cast<int32_t>(texs.size());
    texs.push_back(std::move(t));
    code.push_back(vi);
    note_sampler(s, texs.back().op);
    out.r.resize(std::min<size_t>(ncomp(in.operand(0)), 4));
    return out;
}

Val Lowering::texture_size(const Inst& in) {
    const SamplerRef s = sampler_of(in.operand(2));
    const spirv::Type& img = m.type(s.image_type);
    VTex t;
    t.op.slot = static_cast<uint8_t>(s.slot);
    t.op.slots = static_cast<uint8_t>(s.count);
    t.slot_index = s.index;
    t.extra.push_back(in.op == spv::OpImageQuerySizeLod ? scalar(in.operand(3)) : k(0));
    if (in.op == spv::OpImageQueryLevels) t.op.query = isa::TexOperands::Levels;
    // The texture unit answers (width, height, depth or layers); a 1D
    // array's layers are the second component GLSL returns (its height is 1).
    const bool layers =
        (img.arrayed || img.dim == spv::Dim3D) && t.op.query == isa::TexOperands::Size;
    Val out;
    for (int c = 0; c < (layers ? 3 : 2); ++c) t.dst[size_t(c)] = vreg();
    if (!layers) t.dst[2] = t.dst[0];
    t.dst[3] = t.dst[0];
    if (img.dim == spv::Dim1D && img.arrayed)
        out.r = {t.dst[0], t.dst[2]};
    else
        out.r = {t.dst[0], t.dst[1], t.dst[2]};
    VInstr vi;
    vi.op = Op::TXS;
    vi.tex = static_cast<int32_t>(texs.size());
    texs.push_back(std::move(t));
    code.push_back(vi);
    out.r.resize(ncomp(in.operand(0)), out.r[0]);
    return out;
}

void Lowering::note_sampler(const SamplerRef& s, const isa::TexOperands& op) {
    for (uint32_t e = 0; e < s.count; ++e) {
        bool known = false;
        for (const auto& u : prog.samplers) known |= u.slot == s.slot + e;
        if (!known) prog.samplers.push_back({s.slot + e, op.dim, op.shadow});
    }
}

}  // namespace gpusim::shader::lowering
