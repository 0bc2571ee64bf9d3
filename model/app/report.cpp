#include "app/report.hpp"

#include <fmt/format.h>

#include <fstream>

#include "common/error.hpp"

namespace gpusim::app {

using nlohmann::json;

json counters_json(const func::Counters& c) {
    json j = json::object();
    c.each([&](std::string_view name, std::string_view, std::string_view, uint64_t v) { j[std::string(name)] = v; });
    return j;
}

json counter_definitions() {
    json j = json::object();
    func::Counters{}.each([&](std::string_view name, std::string_view unit, std::string_view desc, uint64_t) {
        j[std::string(name)] = {{"unit", unit}, {"description", desc}};
    });
    return j;
}

static std::string mode_name(uint32_t m) {
    static const char* names[] = {"GL_POINTS", "GL_LINES", "GL_LINE_LOOP", "GL_LINE_STRIP",
                                  "GL_TRIANGLES", "GL_TRIANGLE_STRIP", "GL_TRIANGLE_FAN"};
    return m < 7 ? names[m] : fmt::format("0x{:x}", m);
}

json make_report(const RunInfo& info, const func::FunctionalGpu& gpu, const std::vector<uint32_t>& wanted) {
    json r;
    r["schema"] = "gpusim-report";
    r["version"] = kReportVersion;
    r["trace"] = info.trace;
    r["fidelity"] = info.fidelity;
    r["config"] = info.config;
    r["counter_definitions"] = counter_definitions();
    json frames = json::array();
    func::Counters total;
    for (const auto& f : gpu.frames()) {
        if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), f.index) == wanted.end()) continue;
        json jf;
        jf["index"] = f.index;
        jf["present_call"] = f.present_call;
        jf["width"] = f.width;
        jf["height"] = f.height;
        jf["counters"] = counters_json(f.totals);
        json draws = json::array();
        for (size_t i = f.first_draw; i < f.first_draw + f.num_draws; ++i) {
            const auto& d = gpu.draws()[i];
            draws.push_back({{"call", d.call_no},
                             {"program", d.program},
                             {"mode", mode_name(d.mode)},
                             {"count", d.count},
                             {"instances", d.instances},
                             {"early_z", d.early_z},
                             {"counters", counters_json(d.counters)}});
        }
        jf["draws"] = std::move(draws);
        frames.push_back(std::move(jf));
        total.add(f.totals);
    }
    r["frames"] = std::move(frames);
    r["totals"] = counters_json(total);
    return r;
}

void write_json(const std::string& path, const json& j) {
    std::ofstream out(path);
    if (!out) fail("{}: cannot create the file", path);
    out << j.dump(1) << "\n";
    if (!out) fail("{}: error while writing", path);
}

}  // namespace gpusim::app
