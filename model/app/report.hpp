#pragma once

// report.json: the run's statistics in a documented, versioned layout
// (docs/report-schema.md). Everything in it is a count from the model, so
// two runs of one trace and config give byte-identical files; host-side
// figures (seconds, speed) go to host.json instead.

#include <nlohmann/json.hpp>

#include <string>

#include "func/pipeline.hpp"

namespace gpusim::app {

inline constexpr int kReportVersion = 1;

struct RunInfo {
    std::string trace;
    std::string fidelity = "functional";
    nlohmann::json config;
};

nlohmann::json counters_json(const func::Counters& c);
nlohmann::json counter_definitions();
nlohmann::json make_report(const RunInfo& info, const func::FunctionalGpu& gpu, const std::vector<uint32_t>& frames);
void write_json(const std::string& path, const nlohmann::json& j);

}  // namespace gpusim::app
