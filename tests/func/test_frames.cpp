// Regression: every frame of every committed capture against Mesa's own
// renderings. A frame matches when its PSNR against llvmpipe is at least
// 40 dB, or, where llvmpipe and softpipe are further apart than that, when it
// is no more than 1 dB further from llvmpipe than softpipe is. Where softpipe
// cannot replay a capture at all (it has no OpenGL 4 context; capture.sh
// leaves softpipe/UNAVAILABLE saying so), the rule is 40 dB against llvmpipe.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "app/frames.hpp"
#include "app/simulation.hpp"
#include "support/paths.hpp"

using namespace gpusim;

namespace {

struct Collect final : func::FrameSink {
    std::vector<func::Image> frames;
    void frame(uint32_t, func::Image img) override { frames.push_back(std::move(img)); }
};

}  // namespace

class MesaFrames : public ::testing::TestWithParam<test::ManifestEntry> {};

TEST_P(MesaFrames, EveryFrameMatches) {
    const auto& e = GetParam();
    Collect frames;
    app::SimulationOptions o;
    o.trace = e.trace.string();
    config::set(o.config, "sim.fidelity=functional");
    o.frame_sink = &frames;
    app::Simulation(std::move(o)).run();
    ASSERT_EQ(frames.frames.size(), size_t(e.frames));
    const auto notes = test::reference_notes();
    const auto dir = e.trace.parent_path() / e.trace.stem();
    for (size_t i = 0; i < frames.frames.size(); ++i) {
        const auto name = app::frame_name(uint32_t(i));
        auto note = notes.find({e.name, int(i)});
        if (note != notes.end()) {
            // Not a reference: the frame is still drawn, and is not blank.
            size_t lit = 0;
            for (uint8_t c : frames.frames[i].rgb) lit += c != 0;
            EXPECT_GT(lit, frames.frames[i].rgb.size() / 100) << "frame " << i;
            std::cout << "[ NOTE     ] " << e.name << " frame " << i
                      << " has no reference: " << note->second << "\n";
            continue;
        }
        const func::Image lp = func::read_png((dir / "llvmpipe" / name).string());
        std::optional<func::Image> sp;
        if (!std::filesystem::exists(dir / "softpipe" / "UNAVAILABLE"))
            sp = func::read_png((dir / "softpipe" / name).string());
        const app::Verdict v = app::judge(frames.frames[i], lp, sp);
        EXPECT_TRUE(v.matches) << e.name << " frame " << i << ": " << v.vs_llvmpipe
                               << " dB from llvmpipe, " << v.vs_softpipe
                               << " dB from softpipe, which is " << v.mesa_apart
                               << " dB from llvmpipe";
        std::cout << "[ FRAME    ] " << e.name << " " << i << ": llvmpipe " << v.vs_llvmpipe
                  << " dB, softpipe " << v.vs_softpipe << " dB, Mesa apart " << v.mesa_apart
                  << " dB\n";
    }
}

INSTANTIATE_TEST_SUITE_P(Committed, MesaFrames, ::testing::ValuesIn(test::committed_traces()),
                         [](const auto& info) { return test::test_name(info.param.name); });

namespace {

std::string slurp_file(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

// `gpusim run` with more than one thread encodes its PNGs on a thread of its
// own: the files must be those written at once, every one written when
// finish() returns, and a file that cannot be written an error naming it.
TEST(ImageWriter, WritesInTheBackgroundTheFilesItWouldWriteAtOnce) {
    const auto dir = std::filesystem::temp_directory_path() / "gpusim-image-writer";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir / "now");
    std::filesystem::create_directories(dir / "later");
    std::vector<func::Image> images;
    for (uint32_t k = 0; k < 9; ++k) {
        func::Image img;
        img.width = 37 + k;
        img.height = 11;
        img.rgb.resize(size_t(img.width) * img.height * 3);
        for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = uint8_t(i * 7 + k * 31);
        images.push_back(img);
    }
    {
        app::ImageWriter now(false), later(true);
        for (uint32_t k = 0; k < images.size(); ++k) {
            now.write((dir / "now" / app::frame_name(k)).string(), images[k]);
            later.write((dir / "later" / app::frame_name(k)).string(), images[k]);
        }
        later.finish();
        for (uint32_t k = 0; k < images.size(); ++k) {
            const std::string name = app::frame_name(k);
            ASSERT_TRUE(std::filesystem::exists(dir / "later" / name)) << name;
            EXPECT_EQ(slurp_file(dir / "now" / name), slurp_file(dir / "later" / name)) << name;
            const func::Image back = func::read_png((dir / "later" / name).string());
            EXPECT_EQ(back.rgb, images[k].rgb) << name;
        }
    }
    app::ImageWriter later(true);
    const std::string bad = (dir / "missing" / "frame_0000.png").string();
    later.write(bad, images[0]);
    try {
        later.finish();
        FAIL() << "no error for " << bad;
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
    std::filesystem::remove_all(dir);
}
