// The typed configuration: the embedded default and configs/default.yaml
// agree, DRAM presets load before a file's own keys, every built-in config
// is valid, and bad input names the file (or --set) and the key.

#include <gtest/gtest.h>

#include <fstream>

#include "common/error.hpp"
#include "config/config.hpp"
#include "config/gpu_params.hpp"

namespace gpusim::config {
namespace {

std::string error_of(const std::function<void()>& fn) {
    try {
        fn();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

TEST(Config, DefaultYamlIsTheEmbeddedDefault) {
    GpuConfig c = defaults();
    load(c, std::string(GPUSIM_SOURCE_DIR) + "/configs/default.yaml");
    EXPECT_EQ(values(c), values(defaults()));
}

TEST(Config, TheDefaultDramIsItsPresetWithFourChannels) {
    GpuConfig c = defaults();
    set(c, "dram.preset=gddr6-14000");
    set(c, "dram.channels=4");
    EXPECT_EQ(values(c), values(defaults()));
}

TEST(Config, EveryBuiltInConfigLoads) {
    for (const auto& name : config_names()) {
        if (name.rfind("dram/", 0) == 0) continue;
        GpuConfig c = defaults();
        EXPECT_NO_THROW(load(c, name)) << name;
        EXPECT_EQ(c.name, name) << "configs/" << name << ".yaml names itself";
    }
}

TEST(Config, PresetFirstThenTheFilesKeys) {
    GpuConfig c = defaults();
    load_text(c, "dram:\n  channels: 2\n  preset: lpddr4-3200\n", "test.yaml");
    EXPECT_EQ(c.dram_preset, "lpddr4-3200");
    EXPECT_EQ(c.dram_channels, 2) << "the file's key wins over the preset whatever the order";
    EXPECT_EQ(c.dram_cl, 28);
}

TEST(Config, SetOverridesAndDumpRoundTrips) {
    GpuConfig c = defaults();
    set(c, "gpu.cores=8");
    set(c, "l2.size_kb = 1024");
    EXPECT_EQ(c.cores, 8);
    EXPECT_EQ(c.l2_kb, 1024);
    GpuConfig d = defaults();
    load_text(d, dump(c), "dump");
    EXPECT_EQ(values(d), values(c));
}

TEST(Config, ErrorsNameTheFileLineAndKey) {
    GpuConfig c = defaults();
    std::string e = error_of([&] { load_text(c, "gpu:\n  cores: 4\n  coress: 8\n", "my.yaml"); });
    EXPECT_NE(e.find("my.yaml line 3"), std::string::npos) << e;
    EXPECT_NE(e.find("gpu.coress"), std::string::npos) << e;
    e = error_of([&] { load_text(c, "gpu: {cores: lots}\n", "my.yaml"); });
    EXPECT_NE(e.find("'gpu.cores' must be an integer"), std::string::npos) << e;
    e = error_of([&] { set(c, "gpu.cores=0"); });
    EXPECT_NE(e.find("--set gpu.cores=0"), std::string::npos) << e;
    EXPECT_NE(e.find("from 1 to 256"), std::string::npos) << e;
    e = error_of([&] { set(c, "dram.preset=hbm9"); });
    EXPECT_NE(e.find("ddr4-3200"), std::string::npos) << e;
    e = error_of([&] { set(c, "dram.trc=10"); });
    EXPECT_NE(e.find("dram.trc"), std::string::npos) << e;
    e = error_of([&] { load_text(c, "gpu: [1, 2\n", "broken.yaml"); });
    EXPECT_NE(e.find("broken.yaml"), std::string::npos) << e;
    e = error_of([&] { load(c, "/no/such/config.yaml"); });
    EXPECT_NE(e.find("no such config"), std::string::npos) << e;
    e = error_of([&] { set(c, "sim.fidelity=fast"); });
    EXPECT_NE(e.find("functional, approximate, detailed or adaptive"), std::string::npos) << e;
}

TEST(Config, EveryParameterHasAUnitOrIsTextAndADescription) {
    for (const auto& p : parameters()) {
        EXPECT_FALSE(p.description.empty()) << p.key;
        if (p.type == "int" || p.type == "real") {
            EXPECT_FALSE(p.unit.empty()) << p.key;
        }
        EXPECT_FALSE(p.default_text.empty()) << p.key;
    }
}

// A choice is an enum and its names from one place: the config parses and
// prints it by name, and a name it does not have is an error listing them.
TEST(Config, ChoicesParseByNameAndListTheirNamesWhenWrong) {
    EXPECT_EQ(choice_names<Replacement>(), (std::vector<std::string>{"lru", "fifo"}));
    EXPECT_EQ(choice_name(Fidelity::Adaptive), "adaptive");
    GpuConfig c = defaults();
    set(c, "gpu.scheduler=lrr");
    EXPECT_EQ(c.scheduler, Scheduler::Lrr);
    EXPECT_EQ(values(c).at("gpu.scheduler"), "lrr");
    const std::string e = error_of([&] { set(c, "dram.page_policy=half"); });
    EXPECT_NE(e.find("'dram.page_policy' must be open or closed, not 'half'"), std::string::npos)
        << e;
    for (const auto& p : parameters())
        if (p.type == "choice") EXPECT_FALSE(p.default_text.empty()) << p.key;
}

// Each cache has its own replacement policy: l2.replacement used to set
// every cache.
TEST(Config, EachCachesReplacementKeySetsThatCacheOnly) {
    GpuConfig c = defaults();
    set(c, "l2.replacement=fifo");
    GpuParams p = build(c);
    EXPECT_EQ(p.l2.geometry.replacement, mem::Replacement::FIFO);
    EXPECT_EQ(p.texture.l1.geometry.replacement, mem::Replacement::LRU);
    EXPECT_EQ(p.vertex_fetch.l1.geometry.replacement, mem::Replacement::LRU);
    EXPECT_EQ(p.color_cache.geometry.replacement, mem::Replacement::LRU);
    set(c, "tex.l1.replacement=fifo");
    set(c, "rop.cache_replacement=fifo");
    p = build(c);
    EXPECT_EQ(p.texture.l1.geometry.replacement, mem::Replacement::FIFO);
    EXPECT_EQ(p.color_cache.geometry.replacement, mem::Replacement::FIFO);
    EXPECT_EQ(p.depth_cache.geometry.replacement, mem::Replacement::FIFO);
    EXPECT_EQ(p.vertex_fetch.l1.geometry.replacement, mem::Replacement::LRU);
}

// Each block's parameters come from its keys.
TEST(Config, BuildGivesEveryBlockItsOwnParameters) {
    GpuConfig c = defaults();
    load(c, "mobile");
    const GpuParams p = build(c);
    EXPECT_EQ(p.cores, 2u);
    EXPECT_EQ(p.core.warp_width, 16u);
    EXPECT_EQ(p.core.alu_lanes, 16u);
    EXPECT_EQ(p.texture.texels_per_clock, 8u);
    EXPECT_EQ(p.texture.l1.geometry.size_bytes, 8u * 1024);
    EXPECT_EQ(p.rop.pixels_per_clock, 4u);
    EXPECT_EQ(p.copy.clear_pixels_per_clock, 16u) << "clears write at four times the ROP's rate";
    EXPECT_EQ(p.raster.quads_per_clock, 2u);
    EXPECT_EQ(p.l2.geometry.size_bytes, 256u * 1024);
    EXPECT_EQ(p.dram.org.channels, 4u);
    EXPECT_EQ(p.functional.warp_width, 16u);
    EXPECT_EQ(p.fidelity, Fidelity::Approximate);
}

}  // namespace
}  // namespace gpusim::config
