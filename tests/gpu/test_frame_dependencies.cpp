// Timing-only frame sampling's dependency check (gpu/policy/frame_dependencies):
// which frames must render so that every frame that renders reads what a
// full run would have drawn. Command streams built by hand, packet by packet.

#include <gtest/gtest.h>

#include "gcs/packets.hpp"
#include "gcs/registers.hpp"
#include "gpu/policy/frame_dependencies.hpp"

namespace gpusim::gpu {
namespace {

using namespace gcs;

constexpr uint32_t kColor = 0x4000, kDepth = 0x100, kStencil = 0x400;

SurfaceDesc surface(uint64_t address, Format f = Format::RGBA8, uint32_t w = 64, uint32_t h = 64) {
    SurfaceDesc s;
    s.address = address;
    s.width = w;
    s.height = h;
    s.format = f;
    return s;
}

TextureDesc texture_at(const SurfaceDesc& s) {
    TextureDesc t;
    t.format = s.format;
    t.complete = true;
    t.levels = 1;
    t.width = s.width;
    t.height = s.height;
    t.address[0][0] = s.address;
    return t;
}

const SurfaceDesc kBack = surface(0x100000);
const SurfaceDesc kDepthStencil = surface(0x200000, Format::D24S8);
const SurfaceDesc kTarget = surface(0x300000);  // a texture drawn into

struct Stream {
    FrameDependencies deps;
    void send(const Packet& p) { deps.observe(p); }
    void regs(uint32_t reg, uint32_t value) { send(SetRegsPkt{reg, {value}}); }
    void targets(const SurfaceDesc& color, const SurfaceDesc& depth = {}) {
        send(RenderTargetsPkt{color, depth, depth});
    }
    void clear(uint32_t mask) { send(ClearPkt{0, mask}); }
    void draw() { send(DrawPkt{0, 4, 0, 3}); }
    void bind(uint32_t slot, const TextureDesc& t) { send(TexturePkt{slot, t}); }
    void present() { send(PresentPkt{0, 0, kBack}); }
    // A frame that clears the back buffer and depth and draws.
    void plain_frame() {
        targets(kBack, kDepthStencil);
        clear(kColor | kDepth | kStencil);
        draw();
        present();
    }
    std::vector<bool> plan(const std::vector<bool>& must, bool all_wanted = false) const {
        return deps.render_plan(must, [&](uint32_t) { return all_wanted; });
    }
};

std::vector<bool> frames(size_t n, std::initializer_list<size_t> on) {
    std::vector<bool> v(n, false);
    for (size_t f : on) v[f] = true;
    return v;
}

// The plan has one entry per presented frame and one for what follows the
// last present, which always runs.
std::vector<bool> with_tail(std::vector<bool> v) {
    v.push_back(true);
    return v;
}

TEST(FrameDependencies, FramesThatClearWhatTheyDrawIntoNeedOnlyTheFramesThatMust) {
    Stream s;
    for (int f = 0; f < 6; ++f) s.plain_frame();
    EXPECT_EQ(s.plan(frames(6, {0, 3, 4})), with_tail(frames(6, {0, 3, 4})));
}

TEST(FrameDependencies, AWantedFrameRendersAndSoDoesEveryFrame) {
    Stream s;
    for (int f = 0; f < 3; ++f) s.plain_frame();
    EXPECT_EQ(s.plan(frames(3, {}), true), with_tail(frames(3, {0, 1, 2})));
}

TEST(FrameDependencies, AFrameThatDrawsATextureALaterFrameSamplesRenders) {
    Stream s;
    s.plain_frame();  // 0
    // 1: draws into a texture (cleared first) and then the back buffer.
    s.targets(kTarget);
    s.clear(kColor);
    s.draw();
    s.plain_frame();
    s.plain_frame();  // 2
    // 3: samples the texture.
    s.targets(kBack, kDepthStencil);
    s.clear(kColor | kDepth | kStencil);
    s.bind(0, texture_at(kTarget));
    s.draw();
    s.present();
    s.plain_frame();  // 4 (the texture stays bound, so it reads it too)
    EXPECT_EQ(s.plan(frames(5, {3})), with_tail(frames(5, {1, 3})));
    // Frame 4 samples it as well; frame 1 is its only writer.
    EXPECT_EQ(s.plan(frames(5, {4})), with_tail(frames(5, {1, 4})));
    EXPECT_EQ(s.plan(frames(5, {2})), with_tail(frames(5, {2}))) << "nothing read before frame 3";
}

TEST(FrameDependencies, DrawingOverWhatAnEarlierFrameLeftNeedsThatFrame) {
    // No frame clears the texture: each adds to what the last drew (an
    // accumulation), so frame 3's contents need every frame before it.
    Stream s;
    for (int f = 0; f < 4; ++f) {
        s.targets(kTarget);
        s.draw();
        s.plain_frame();
    }
    EXPECT_EQ(s.plan(frames(4, {3})), with_tail(frames(4, {0, 1, 2, 3})));
}

TEST(FrameDependencies, AScissoredClearOrAMaskedClearIsNoFreshStart) {
    for (const bool scissor : {true, false}) {
        Stream s;
        for (int f = 0; f < 3; ++f) {
            if (scissor) {
                s.regs(REG_SCISSOR_ENABLE, 1);
                s.regs(REG_SCISSOR_W, 32);
                s.regs(REG_SCISSOR_H, 64);
            } else {
                s.regs(REG_COLOR_MASK, 0x7);  // alpha kept
            }
            s.targets(kBack);
            s.clear(kColor);
            s.draw();
            s.present();
        }
        EXPECT_EQ(s.plan(frames(3, {2})), with_tail(frames(3, {0, 1, 2})))
            << (scissor ? "scissor" : "colour mask");
    }
    // A scissor box that covers the surface clears all of it.
    Stream s;
    for (int f = 0; f < 3; ++f) {
        s.regs(REG_SCISSOR_ENABLE, 1);
        s.regs(REG_SCISSOR_W, 64);
        s.regs(REG_SCISSOR_H, 64);
        s.targets(kBack);
        s.clear(kColor);
        s.draw();
        s.present();
    }
    EXPECT_EQ(s.plan(frames(3, {2})), with_tail(frames(3, {2})));
}

TEST(FrameDependencies, StencilBytesAreTrackedApartFromDepth) {
    // Frame 0 clears and writes the stencil (the stencil test on); frames 1
    // and 2 clear colour and depth only and draw without the stencil test,
    // which touches no stencil byte; frame 3 tests against the stencil again.
    Stream s;
    for (int f = 0; f < 4; ++f) {
        const bool stencil = f == 0 || f == 3;
        s.regs(REG_DEPTH_TEST_ENABLE, 1);
        s.regs(REG_STENCIL_TEST_ENABLE, stencil ? 1 : 0);
        s.targets(kBack, kDepthStencil);
        s.clear(kColor | kDepth | (f == 0 ? kStencil : 0));
        s.draw();
        s.present();
    }
    EXPECT_EQ(s.plan(frames(4, {2})), with_tail(frames(4, {2}))) << "frame 2 clears all it reads";
    EXPECT_EQ(s.plan(frames(4, {3})), with_tail(frames(4, {0, 3})))
        << "frame 3 reads the stencil frame 0 wrote, not the depth frames 1 and 2 wrote";
}

TEST(FrameDependencies, ACopyCarriesTheDependencyFromItsSourceToItsDestination) {
    Stream s;
    // 0: draws into kTarget, then copies it into a texture.
    const SurfaceDesc copy = surface(0x400000);
    s.targets(kTarget);
    s.clear(kColor);
    s.draw();
    CopySurfacePkt c;
    c.src = kTarget;
    c.dst = copy;
    c.w = c.h = 64;
    s.send(c);
    s.plain_frame();
    s.plain_frame();  // 1
    // 2: samples the copy.
    s.bind(0, texture_at(copy));
    s.plain_frame();
    EXPECT_EQ(s.plan(frames(3, {2})), with_tail(frames(3, {0, 2})));
}

TEST(FrameDependencies, ASnapshotRendersItsFrameAndAQueryDoesNot) {
    Stream s;
    s.plain_frame();
    s.send(SnapshotPkt{7, kBack});
    s.plain_frame();
    s.send(QueryPkt{9, 1, uint32_t(QueryTarget::TimeElapsed), QueryPkt::Begin});
    s.plain_frame();
    s.send(QueryPkt{9, 2, uint32_t(QueryTarget::SamplesPassed), QueryPkt::Begin});
    s.plain_frame();
    EXPECT_EQ(s.plan(frames(4, {})), with_tail(frames(4, {1})))
        << "the snapshot is an image asked for; no command reads a query's result on the GPU";
}

}  // namespace
}  // namespace gpusim::gpu
