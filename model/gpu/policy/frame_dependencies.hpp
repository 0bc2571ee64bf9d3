#pragma once

// Timing-only frame sampling's dependency check (plain C++, no SystemC).
// Frame sampling times a few frames and takes the others' timing from them;
// the others need no pixel work unless what they draw is read later. The
// planning pass through the driver shows every packet to FrameDependencies,
// which records, per frame and in order, the GPU's accesses to surfaces:
//   read    a draw's bound textures, a copy's source, a mipmap build's
//           texture, a wanted frame's presented surface
//   draw    a draw's render targets: written, and (its depth and stencil
//           tests, blending, and so its cost) read
//   write   a copy's destination, a clear that leaves part of a target
//   kill    a clear of a whole target with every bit written
// render_plan() then walks the frames backwards from the ones that must
// render (representatives, warm-ups, wanted frames, frames with snapshots)
// holding the set of surfaces whose contents are still
// read: a frame renders if it must, or if it writes a surface in that set.
// Buffers are written only by the host (uploads always replay), so the
// surfaces are all the GPU can write. No command reads a query's result on
// the GPU (no conditional rendering), so a frame with occlusion queries need
// not render: the report gives those queries no count.

#include <cstdint>
#include <map>
#include <vector>

#include "gcs/packets.hpp"
#include "gcs/registers.hpp"

namespace gpusim::gpu {

class FrameDependencies {
  public:
    void observe(const gcs::Packet& p);

    // Per frame (one past the last presented frame, for packets after the
    // last present): whether its GPU work must run. `must[f]`: frames that
    // render whatever later frames read (missing entries: false);
    // `wanted(f)`: frames whose presented image is written out.
    template <typename Wanted>
    std::vector<bool> render_plan(const std::vector<bool>& must, Wanted&& wanted) const;

  private:
    enum class Kind : uint8_t { Read, Draw, Write, Kill, Present };
    struct Access {
        Kind kind;
        uint64_t lo, hi;  // [lo, hi)
        bool operator==(const Access&) const = default;
    };
    struct Frame {
        std::vector<Access> accesses;
        bool must = false;  // a snapshot
    };
    // What of a surface an access touches: depth (or all of a surface
    // without stencil) and stencil.
    static constexpr uint8_t kDepth = 1, kStencil = 2;
    void add(Kind k, uint64_t address, uint64_t bytes);
    void range(Kind k, gcs::Format f, uint64_t address, uint64_t bytes, uint8_t aspects);
    void surface(Kind k, const gcs::SurfaceDesc& s, uint8_t aspects = kDepth | kStencil);
    void texture(Kind k, const gcs::TextureDesc& t);
    void clear(const gcs::ClearPkt& c);
    // Whether [lo, hi) overlaps a live surface.
    static bool overlaps(const std::map<uint64_t, uint64_t>& live, uint64_t lo, uint64_t hi);
    static void make_live(std::map<uint64_t, uint64_t>& live, uint64_t lo, uint64_t hi);
    static void kill(std::map<uint64_t, uint64_t>& live, uint64_t lo, uint64_t hi);
    bool plan_frame(const Frame& f, bool must, bool wanted,
                    std::map<uint64_t, uint64_t>& live) const;

    gcs::RegisterFile regs_ = gcs::default_registers();
    gcs::RenderTargetsPkt targets_;
    gcs::MoreColorTargetsPkt more_;
    std::map<uint32_t, gcs::TextureDesc> textures_;  // by slot
    std::vector<Frame> frames_;
    Frame open_;  // the frame being recorded
    // Draws repeat the same accesses: the ones since the last kill or
    // write, not recorded twice.
    std::vector<Access> seen_;
};

template <typename Wanted>
std::vector<bool> FrameDependencies::render_plan(const std::vector<bool>& must,
                                                 Wanted&& wanted) const {
    const size_t n = frames_.size();
    std::vector<bool> render(n + 1, false);
    std::map<uint64_t, uint64_t> live;  // lo -> hi, disjoint
    for (size_t i = n + 1; i-- > 0;) {
        const Frame& f = i < n ? frames_[i] : open_;
        const bool m = i == n || (i < must.size() && must[i]) || wanted(uint32_t(i));
        render[i] = plan_frame(f, m, i < n && wanted(uint32_t(i)), live);
    }
    return render;
}

}  // namespace gpusim::gpu
