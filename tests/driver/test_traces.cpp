// Every committed capture replays through the driver with no unsupported
// call, and gives the frames its manifest line records.

#include <gtest/gtest.h>

#include "driver/gl_driver.hpp"
#include "support/paths.hpp"

using namespace gpusim;

class CommittedTrace : public ::testing::TestWithParam<test::ManifestEntry> {};

TEST_P(CommittedTrace, ReplaysWithNoUnsupportedCall) {
    const auto& e = GetParam();
    driver::NullSink sink;
    driver::DriverOptions o;  // unsupported calls are errors
    driver::DriverStats st;
    ASSERT_NO_THROW(st = driver::replay_trace(e.trace.string(), sink, o));
    EXPECT_TRUE(st.unsupported.empty());
    EXPECT_EQ(st.frames.size(), size_t(e.frames));
    uint64_t draws = 0;
    for (const auto& f : st.frames) draws += f.draws;
    EXPECT_GT(draws, 0u);
    EXPECT_FALSE(st.programs.empty());
    EXPECT_TRUE(st.gl_errors.empty()) << st.gl_errors.begin()->first;
}

INSTANTIATE_TEST_SUITE_P(Committed, CommittedTrace, ::testing::ValuesIn(test::committed_traces()),
                         [](const auto& info) { return test::test_name(info.param.name); });
