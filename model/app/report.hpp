#pragma once

// report.json: the run's statistics in a documented, versioned layout
// (docs/report-schema.md). Everything in it is a count from the model, so
// two runs of one trace and config give byte-identical files; host-side
// figures (seconds, speed) go to host.json instead.

#include <nlohmann/json.hpp>

#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "common/background.hpp"
#include "func/pipeline.hpp"
#include "gpu/gpu.hpp"
#include "gpu/policy/clustering.hpp"

namespace gpusim::app {

inline constexpr int kReportVersion = 3;

struct RunInfo {
    std::string trace;
    config::Fidelity fidelity = config::Fidelity::Functional;
    nlohmann::json config;
    config::Sampling sampling = config::Sampling::None;
    gpu::FrameClusters clusters;       // frame sampling's choice
    std::vector<uint32_t> unrendered;  // frames timing-only sampling did not render
};

nlohmann::json counters_json(const func::Counters& c);
nlohmann::json counter_definitions();
// `timing` is null at the functional fidelity.
// The whole report in memory; without `with_draws`, the frames leave out
// their draws (for the summary table).
nlohmann::json make_report(const RunInfo& info, const func::FunctionalGpu& gpu,
                           const std::vector<uint32_t>& frames, const gpu::Gpu* timing = nullptr,
                           bool with_draws = true);
// The same report written to `path` as write_json(path, make_report(...))
// writes it, byte for byte, one frame at a time: the report's size does not
// add to the memory a run needs.
void write_report(const std::string& path, const RunInfo& info, const func::FunctionalGpu& gpu,
                  const std::vector<uint32_t>& frames, const gpu::Gpu* timing = nullptr);

// A report entry as JSON text (nlohmann's dump(1) layout), with values still
// to be dumped into it: each `value` (or what `make` makes) at offset `at`,
// its lines `indent` in.
struct EntryText {
    std::string text;
    struct Later {
        size_t at, indent;
        nlohmann::json value;
        std::function<nlohmann::json()> make;
    };
    std::vector<Later> later;
    std::string str() const;  // the whole text
};

// The timing entries of the frames estimated from each representative frame
// (by representative), as text (nlohmann's dump(1)).
using FrameTimings = std::map<int64_t, std::string>;

// The same report again, written while the run goes: each frame's entry as
// soon as its figures are final (into PATH.frames, a file of its own), so
// that the run can let go of its draws' records; finish() then writes PATH
// from everything else and that file. Byte for byte write_report's.
class ReportStream {
  public:
    // `background`: frames' entries are serialized and written on a host
    // thread of their own (the file is the same).
    ReportStream(std::string path, std::vector<uint32_t> wanted, bool background = false);
    ~ReportStream();  // removes PATH.frames
    // Writes the entries of the frames up to the first whose figures are
    // not final yet (a frame estimated from a representative still to run);
    // returns the first draw and the first query not yet written: nothing
    // reads those before them again.
    struct Written {
        size_t draws = 0, queries = 0;
    };
    Written write_ready(const func::FunctionalGpu& gpu, const gpu::Gpu* timing);
    // Writes the rest and PATH (every frame final by then).
    void finish(const RunInfo& info, const func::FunctionalGpu& gpu, const gpu::Gpu* timing);

  private:
    std::string path_, frames_path_;
    std::ofstream frames_;
    std::vector<uint32_t> wanted_;
    uint32_t next_ = 0;  // the first frame not yet written
    bool any_ = false;   // an entry written
    FrameTimings rep_timing_;
    std::unique_ptr<Background> jobs_;  // writes frames_
};
// The timing figures of one stretch of simulated time; `full` adds every
// statistic by name.
nlohmann::json timing_json(const gpu::Gpu& g, const gpu::Interval& iv, bool full);
// The readable summary `gpusim run` prints.
std::string summary_table(const nlohmann::json& report);
void write_json(const std::string& path, const nlohmann::json& j);

}  // namespace gpusim::app
