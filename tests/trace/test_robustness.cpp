// Bad input never crashes: every committed capture cut at many offsets, and
// random bytes, give a clear error (or, cut exactly between two chunks at an
// event boundary, a shorter valid trace). CI also runs this under
// AddressSanitizer and UndefinedBehaviorSanitizer.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "common/error.hpp"
#include "driver/gl_driver.hpp"
#include "support/paths.hpp"
#include "trace/parser.hpp"

using namespace gpusim;

namespace {

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

std::filesystem::path write_tmp(const std::string& name, const std::string& bytes) {
    auto dir = std::filesystem::temp_directory_path() / "gpusim_robustness";
    std::filesystem::create_directories(dir);
    auto p = dir / name;
    std::ofstream(p, std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return p;
}

// Offsets where snappy chunks start: a cut there leaves whole chunks only.
std::vector<size_t> chunk_starts(const std::string& f) {
    std::vector<size_t> starts;
    size_t at = 2;
    while (at + 4 <= f.size()) {
        starts.push_back(at);
        uint32_t n = uint8_t(f[at]) | uint8_t(f[at + 1]) << 8 | uint8_t(f[at + 2]) << 16 |
                     uint32_t(uint8_t(f[at + 3])) << 24;
        at += 4 + n;
    }
    starts.push_back(at);
    return starts;
}

// Parses the whole file; returns the error message, or "" if it parsed.
std::string parse(const std::filesystem::path& p, size_t* calls = nullptr) {
    try {
        trace::Parser parser(p.string());
        trace::Call c;
        size_t n = 0;
        while (parser.next(c)) ++n;
        if (calls) *calls = n;
        return "";
    } catch (const Error& e) {
        return e.what();
    }
}

}  // namespace

class Truncated : public ::testing::TestWithParam<test::ManifestEntry> {};

TEST_P(Truncated, ClearErrorAtEveryCut) {
    const auto& e = GetParam();
    const std::string full = slurp(e.trace);
    ASSERT_GT(full.size(), 1000u);
    size_t total_calls = 0;
    ASSERT_EQ(parse(e.trace, &total_calls), "");
    const auto starts = chunk_starts(full);
    std::vector<size_t> cuts = {0, 1, 2, 3, 5, 6, 9, full.size() - 1, full.size() - 3};
    std::mt19937_64 rng(12345);
    for (int k = 0; k < 20; ++k)
        cuts.push_back(std::uniform_int_distribution<size_t>(0, full.size() - 1)(rng));
    for (size_t s : starts) {
        for (size_t d : {size_t(0), size_t(1), size_t(4), size_t(5)})
            if (s + d < full.size()) cuts.push_back(s + d);
    }
    for (size_t cut : cuts) {
        auto p = write_tmp(e.name + ".cut", full.substr(0, cut));
        size_t calls = 0;
        std::string err = parse(p, &calls);
        bool at_chunk = std::find(starts.begin(), starts.end(), cut) != starts.end() && cut > 2;
        if (err.empty()) {
            // Only a cut between chunks can leave a valid (shorter) trace.
            EXPECT_TRUE(at_chunk) << "cut at " << cut << " of " << full.size()
                                  << " parsed without error";
            EXPECT_LE(calls, total_calls);
        } else {
            EXPECT_NE(err.find(p.string()), std::string::npos)
                << "error does not name the file: " << err;
            EXPECT_TRUE(err.find("truncated") != std::string::npos ||
                        err.find("corrupt") != std::string::npos ||
                        err.find("not a") != std::string::npos ||
                        err.find("empty trace") != std::string::npos)
                << err;
        }
    }
}

TEST_P(Truncated, DriverStopsCleanlyOnACutTrace) {
    const auto& e = GetParam();
    const std::string full = slurp(e.trace);
    // Cut in the middle of the data: the driver sees a prefix, then the error.
    auto p = write_tmp(e.name + ".half", full.substr(0, full.size() / 2));
    driver::NullSink sink;
    driver::DriverOptions o;
    try {
        driver::replay_trace(p.string(), sink, o);
    } catch (const Error& err) {
        EXPECT_NE(std::string(err.what()).find(p.string()), std::string::npos) << err.what();
        return;
    }
    // A cut exactly at a chunk boundary is a valid shorter trace.
    auto starts = chunk_starts(full);
    EXPECT_NE(std::find(starts.begin(), starts.end(), full.size() / 2), starts.end());
}

INSTANTIATE_TEST_SUITE_P(Committed, Truncated, ::testing::ValuesIn(test::committed_traces()),
                         [](const auto& info) { return test::test_name(info.param.name); });

TEST(RandomBytes, NeverCrash) {
    std::mt19937_64 rng(777);
    for (int k = 0; k < 300; ++k) {
        size_t n = std::uniform_int_distribution<size_t>(0, 4000)(rng);
        std::string bytes(n, '\0');
        for (auto& c : bytes) c = static_cast<char>(rng());
        if (k % 2 == 0 && n >= 2) {
            bytes[0] = 'a';  // past the magic check, into the chunk reader
            bytes[1] = 't';
        }
        auto p = write_tmp("random.trace", bytes);
        std::string err = parse(p);
        if (n < 6) {
            EXPECT_FALSE(err.empty());
        }
    }
}

TEST(RandomBytes, CorruptChunkContentsNeverCrash) {
    // Valid snappy chunks holding random event bytes: exercises the event and
    // value decoder rather than the container.
    const auto traces = test::committed_traces();
    ASSERT_FALSE(traces.empty());
    const std::string full = slurp(traces.front().trace);
    std::mt19937_64 rng(99);
    for (int k = 0; k < 200; ++k) {
        std::string damaged = full;
        // Flip bytes after the first chunk header; snappy rejects most, and
        // the ones it accepts decode to garbage events.
        for (int f = 0; f < 3; ++f) {
            size_t at = std::uniform_int_distribution<size_t>(6, damaged.size() - 1)(rng);
            damaged[at] = static_cast<char>(rng());
        }
        auto p = write_tmp("damaged.trace", damaged);
        parse(p);  // must return or throw gpusim::Error, never crash
    }
}
