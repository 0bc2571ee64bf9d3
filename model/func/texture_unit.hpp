#pragma once

// The texture unit's functional core: addressing and wrap modes, LOD from
// quad derivatives, mipmap selection, nearest / bilinear / trilinear and
// anisotropic filtering, cube maps, shadow compare, every surface format.
// Follows the OpenGL ES 3.2 specification, §8.14 "Texture Minification" and
// §8.15 "Texture Magnification", and EXT_texture_filter_anisotropic.

#include <array>
#include <cstdint>
#include <vector>

#include "func/memory.hpp"
#include "func/pipeline_config.hpp"
#include "func/texel.hpp"
#include "gcs/packets.hpp"
#include "isa/interpreter.hpp"

namespace gpusim::func {

// How a lane's lookup was filtered, for the per-mode counters.
enum class FilterMode : uint8_t { Nearest, Bilinear, Trilinear, Anisotropic, Count };
inline constexpr size_t kFilterModes = static_cast<size_t>(FilterMode::Count);
const char* filter_mode_name(FilterMode m);

struct TextureCounters {
    uint64_t requests = 0;                         // TEX instructions answered (per warp)
    std::array<uint64_t, kFilterModes> lookups{};  // lanes sampled
    std::array<uint64_t, kFilterModes> texels{};   // texel reads
    std::array<uint64_t, kFilterModes>
        probes{};  // bilinear/point probes (anisotropic takes several)
    uint64_t shadow_compares = 0,
             shadow_passes = 0;  // depth comparisons (one per texel read) and those that passed
    void add(const TextureCounters& o);
};

class TextureUnit final : public isa::TextureSampler {
  public:
    explicit TextureUnit(const GpuMemory& mem, AnisoFilter aniso = AnisoFilter::Ewa)
        : mem_(mem), aniso_(aniso) {}

    void bind(uint32_t slot, const gcs::TextureDesc& desc);
    // Every texel address read goes to this warp trace (for the timing
    // model's caches) while it is set.
    void set_trace(isa::WarpTrace* t) { trace_ = t; }

    void sample(const Request& r, float* const out[4]) override;
    void size(uint32_t slot, int32_t lod, uint32_t out[3]) override;
    uint32_t levels(uint32_t slot) override;

    const TextureCounters& counters() const { return counters_; }
    // Also forgets the decoded compressed blocks: called as a draw starts,
    // after which its textures' memory does not change.
    void add_counters(const TextureCounters& c) { counters_.add(c); }
    void reset_counters() {
        counters_ = {};
        blocks_.clear();
    }
    // The memory of every level of every texture bound.
    void bound_memory(MemoryRanges& out) const;
    // The same for the slots [first, first + count) alone.
    void bound_memory(uint32_t first, uint32_t count, MemoryRanges& out) const;

    // One lookup of a bound texture at (s, t[, r]) with a given LOD and
    // derivatives; exposed for tests.
    struct Lookup {
        float s = 0, t = 0, r = 0;
        float layer = 0;  // an array's (a cube map array's cube)
        float dref = 0;
        float lod = 0;  // lambda before clamping, already including bias
        bool explicit_lod = false;
        float dsdx = 0, dtdx = 0, dsdy = 0, dtdy = 0;  // in normalized coordinates
        float drdx = 0, drdy = 0;                      // a 3D texture's r
        bool have_derivatives = false;
        // textureOffset and friends: texels added to the level's u, v and w
        // (GL 4.6 §8.14.2, u = s w + du), so they move with the level.
        int32_t du = 0, dv = 0, dw = 0;
    };
    RGBA lookup(uint32_t slot, const Lookup& l, FilterMode* mode = nullptr);
    // textureGather: component op.component of the four texels (GL order).
    RGBA gather(uint32_t slot, const Lookup& l, const isa::TexOperands& op);
    // textureQueryLod: (the level accessed, lambda), relative to the base level.
    std::array<float, 2> query_lod(uint32_t slot, const Lookup& l) const;

  private:
    // A level's images: a cube map's faces, or a layered level's layers
    // (one after the other, layer_bytes apart, from face[0]).
    struct Level {
        const uint8_t* face[gcs::kMaxFaces] = {};
        uint64_t address[gcs::kMaxFaces] = {};
        gcs::SurfaceLayout layout;  // of texels, or of a compressed format's blocks
        uint32_t w = 0, h = 0;      // texels (a multisample level's sample slots)
        uint32_t images = 1;        // layers (a 3D level's slices); a cube map's 6
        uint64_t layer_bytes = 0;
        const uint8_t* image(uint32_t i, uint64_t& addr) const {
            if (layer_bytes == 0) {
                addr = address[i];
                return face[i];
            }
            addr = address[0] + i * layer_bytes;
            return face[0] ? face[0] + i * layer_bytes : nullptr;
        }
    };
    struct Bound {
        gcs::TextureDesc desc;
        std::vector<Level> levels;
        uint32_t bpp = 0;
        bool valid = false;
        // RGBA8 or RGBX8 read without depth compare: filter_level's bilinear
        // fast path decodes them itself.
        bool unorm8 = false, opaque = false;
        bool compressed = false, srgb = false;
    };
    // The texels of a compressed block, decoded once for the lookups that
    // read it: a small direct-mapped store of recently decoded blocks, keyed
    // by their address (texture memory does not change during a draw).
    struct DecodedBlock {
        uint64_t address = ~uint64_t(0);
        gcs::Format format = gcs::Format::None;
        RGBA texel[16];
    };
    static constexpr size_t kDecodedBlocks = 64;
    const RGBA* decoded_block(gcs::Format f, uint64_t address, const uint8_t* bytes);

    RGBA fetch(const Bound& b, uint32_t slot, uint32_t level, uint32_t face, int32_t x, int32_t y,
               FilterMode m);
    // One level at (s, t) (and a 3D texture's l.r) of image `face`.
    RGBA filter_level(const Bound& b, uint32_t slot, uint32_t level, uint32_t face, float s,
                      float t, bool linear, const Lookup& l, FilterMode m);
    // Within one 2D image of a level; a linear filter's four texels
    // (i0j0, i1j0, i0j1, i1j1) to `corners` when given.
    RGBA filter_image(const Bound& b, uint32_t slot, uint32_t level, uint32_t face, float s,
                      float t, bool linear, const Lookup& l, FilterMode m, RGBA* corners = nullptr);
    static uint32_t image_of(const gcs::TextureDesc& d, const Lookup& l, float& s, float& t);
    static void footprint(const Bound& b, uint32_t base, const Lookup& l, float& px, float& py);
    float compare(const Bound& b, float dref, float texel) const;
    // One bilinear or point probe of a lookup filtered `m`, for the counters and the warp trace.
    void count_probe(FilterMode m);
    // One texel, depth-compared when the sampler compares.
    RGBA texel(const Bound& b, uint32_t slot, uint32_t level, uint32_t face, int32_t x, int32_t y,
               const Lookup& l, FilterMode m);
    RGBA ewa(const Bound& b, uint32_t slot, uint32_t level, uint32_t face, float s, float t,
             const Lookup& l);

    const GpuMemory& mem_;
    AnisoFilter aniso_;
    std::vector<Bound> slots_;
    TextureCounters counters_;
    isa::WarpTrace* trace_ = nullptr;
    std::vector<DecodedBlock> blocks_;  // allocated at the first compressed lookup
};

}  // namespace gpusim::func
