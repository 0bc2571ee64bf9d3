// The shader cache on disk: a linked program survives encoding exactly, an
// entry is found only under its own key and build, anything damaged is a
// miss, failures are never kept, and link_program reads what the cache holds.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/error.hpp"
#include "shader/frontend.hpp"
#include "shader/program_cache.hpp"

using namespace gpusim;
using namespace gpusim::shader;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_program_cache" / name;
    fs::remove_all(d);
    return d;
}

// A program with something in every part of the interface: loose uniforms
// (a matrix, an array), a named block, samplers, attributes, two outputs.
std::vector<ShaderSource> full_program(const std::string& salt) {
    return {
        {Stage::Vertex,
         "#version 300 es\nin vec4 pos;\nin vec2 uv;\nuniform mat4 mvp;\nuniform vec4 k[3];\n"
         "layout(std140) uniform Scene { vec4 fog; mat4 view; };\nout vec2 v_uv;\n"
         "void main(){ v_uv = uv; gl_Position = view * mvp * pos + k[2] + fog; } // " +
             salt + "\n",
         "vs"},
        {Stage::Fragment,
         "#version 300 es\nprecision mediump float;\nin vec2 v_uv;\nuniform sampler2D a;\nuniform "
         "sampler2D b[2];\n"
         "layout(location = 0) out vec4 c0;\nlayout(location = 1) out vec4 c1;\n"
         "void main(){ c0 = texture(a, v_uv); c1 = texture(b[1], v_uv) + texture(b[0], v_uv); }\n",
         "fs"},
    };
}

}  // namespace

TEST(ProgramCache, ALinkedProgramSurvivesEncodingExactly) {
    const LinkedProgram p = link_program(full_program("encode"), {{"uv", 3}}, Dialect::ES);
    ASSERT_EQ(p.stages.size(), 2u);
    ASSERT_FALSE(p.iface.blocks.empty());
    ASSERT_FALSE(p.iface.sampler_binding_slot.empty());
    ASSERT_EQ(p.iface.outputs.size(), 2u);
    const std::string bytes = encode_program(p);
    const std::optional<LinkedProgram> q = decode_program(bytes);
    ASSERT_TRUE(q.has_value());
    EXPECT_TRUE(*q == p);
    EXPECT_EQ(encode_program(*q), bytes);
    // Every truncation, and one byte too many, is not a program.
    for (size_t n = 0; n < bytes.size(); n += 1 + n / 16)
        EXPECT_FALSE(decode_program(std::string_view(bytes).substr(0, n)).has_value())
            << n << " bytes";
    EXPECT_FALSE(decode_program(bytes + "x").has_value());
    // A count that claims more than is left does not allocate it.
    std::string huge = bytes;
    huge[4] = huge[5] = huge[6] = huge[7] = '\xff';  // the uniform count
    EXPECT_FALSE(decode_program(huge).has_value());
}

TEST(ProgramCache, AnEntryIsFoundOnlyUnderItsOwnKeyAndBuild) {
    const fs::path dir = scratch("keys");
    DiskCache c(dir, "build-a");
    EXPECT_FALSE(c.get("k1").has_value());
    c.put("k1", "value one");
    c.put("k2", std::string("two\0bytes", 9));
    EXPECT_EQ(c.get("k1"), "value one");
    EXPECT_EQ(c.get("k2"), std::string("two\0bytes", 9));
    EXPECT_FALSE(c.get("k3").has_value());
    EXPECT_EQ(c.stats().hits, 2u);
    EXPECT_EQ(c.stats().misses, 2u);
    EXPECT_EQ(c.stats().writes, 2u);
    // Another build does not read this one's entries.
    DiskCache other(dir, "build-b");
    EXPECT_FALSE(other.get("k1").has_value());
    // An entry copied over another key's file (as a hash collision would
    // leave it) answers only for its own key.
    fs::copy_file(c.entry_path("k1"), c.entry_path("k3"), fs::copy_options::overwrite_existing);
    EXPECT_FALSE(c.get("k3").has_value());
    EXPECT_EQ(c.get("k1"), "value one");
    // No temporary file is left behind.
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        ++files;
        EXPECT_EQ(e.path().extension(), ".bin") << e.path();
    }
    EXPECT_EQ(files, 3u);
}

TEST(ProgramCache, ADamagedEntryIsAMissAndIsWrittenAgain) {
    const fs::path dir = scratch("damaged");
    DiskCache c(dir, "build");
    c.put("key", "the value");
    const fs::path f = c.entry_path("key");
    const auto size = fs::file_size(f);
    for (uintmax_t n : {uintmax_t(0), uintmax_t(5), size / 2, size - 1}) {
        c.put("key", "the value");
        fs::resize_file(f, n);
        EXPECT_FALSE(c.get("key").has_value()) << "truncated to " << n;
    }
    std::ofstream(f, std::ios::binary | std::ios::trunc) << "not an entry at all";
    EXPECT_FALSE(c.get("key").has_value());
    c.put("key", "the value");
    EXPECT_EQ(c.get("key"), "the value");
}

TEST(ProgramCache, AFolderThatCannotBeWrittenWarnsAndDoesNotFail) {
    const fs::path dir = scratch("blocked");
    fs::create_directories(dir.parent_path());
    std::ofstream(dir) << "a file where the folder should be";
    DiskCache c(dir / "sub", "build");
    testing::internal::CaptureStderr();
    c.put("k", "v");
    c.put("k2", "v");
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("shader cache"), std::string::npos) << err;
    EXPECT_EQ(err.find("shader cache", err.find("shader cache") + 1), std::string::npos)
        << "warned once: " << err;
    EXPECT_FALSE(c.get("k").has_value());
    EXPECT_EQ(c.stats().writes, 0u);
}

TEST(ProgramCache, LinkAndCompileUseTheCacheAndNeverKeepAFailure) {
    const fs::path dir = scratch("link");
    DiskCache c(dir, "build");
    set_disk_cache(&c);
    // A compile: kept once it succeeds, then answered from the cache.
    const ShaderSource vs{Stage::Vertex,
                          "attribute vec4 p;\nvoid main(){ gl_Position = p * 2.0; }\n", "vs"};
    check_compiles(vs, Dialect::ES);
    EXPECT_EQ(c.stats().writes, 1u);
    check_compiles(vs, Dialect::ES);
    EXPECT_EQ(c.stats().hits, 1u);
    EXPECT_EQ(c.stats().writes, 1u);
    // A link is kept under "link" + its key, and equals what was linked.
    const auto prog = full_program("link");
    const LinkedProgram linked = link_program(prog, {}, Dialect::ES);
    const std::optional<std::string> stored = c.get("link" + program_key(prog, {}, Dialect::ES));
    ASSERT_TRUE(stored.has_value());
    EXPECT_TRUE(decode_program(*stored) == linked);
    // What the cache holds is what link_program answers for a program it has
    // not linked in this process: here an entry changed on purpose.
    const auto other = full_program("planted");
    LinkedProgram planted = linked;
    planted.iface.default_block_size = 12345;
    c.put("link" + program_key(other, {}, Dialect::ES), encode_program(planted));
    EXPECT_EQ(link_program(other, {}, Dialect::ES).iface.default_block_size, 12345u);
    // A damaged entry is linked again and rewritten.
    const auto third = full_program("damaged");
    const std::string key3 = "link" + program_key(third, {}, Dialect::ES);
    c.put(key3, "garbage");
    EXPECT_EQ(link_program(third, {}, Dialect::ES).iface, linked.iface);
    ASSERT_TRUE(c.get(key3).has_value());
    EXPECT_TRUE(decode_program(*c.get(key3)).has_value());
    // Failures: each attempt fails with its own message; nothing is written.
    const uint64_t writes = c.stats().writes;
    const ShaderSource bad{Stage::Fragment,
                           "precision mediump float;\nvoid main(){ gl_FragColor = vec4(nope); }\n",
                           "shader 4"};
    for (int i = 0; i < 2; ++i) {
        EXPECT_THROW(check_compiles(bad, Dialect::ES), Error);
        EXPECT_THROW(link_program({vs, bad}, {}, Dialect::ES), Error);
    }
    EXPECT_EQ(c.stats().writes, writes);
    set_disk_cache(nullptr);
}

TEST(ProgramCache, TheBuildFingerprintNamesThisExecutable) {
    // Linked with a GNU build ID (Debian's toolchain default); the
    // executable's comes first, then each loaded library's.
    const std::string f = build_fingerprint();
    ASSERT_FALSE(f.empty());
    EXPECT_EQ(f.rfind("exe=", 0), 0u) << f;
    EXPECT_NE(f.find("libc.so"), std::string::npos) << f;
    EXPECT_EQ(build_fingerprint(), f);
}
