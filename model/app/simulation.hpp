#pragma once

// One run of a trace through the model, the way `gpusim run` does it and
// the way sweeps, regressions (which start `gpusim run`) and the tests get
// it: the functional GPU always; at a timing fidelity, a first pass through
// the driver (what the trace uses, each frame's measures for frame
// sampling), then the SystemC GPU built for it; and the report. The one
// place that turns the config's fidelity and sampling into what runs.

#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/report.hpp"
#include "config/gpu_params.hpp"
#include "driver/gl_driver.hpp"
#include "func/pipeline.hpp"
#include "gpu/gpu.hpp"
#include "gpu/policy/clustering.hpp"
#include "gpu/policy/frame_dependencies.hpp"

namespace gpusim::app {

struct SimulationOptions {
    std::string trace;  // an apitrace .trace or a .gcs command stream
    config::GpuConfig config = config::defaults();
    std::vector<uint32_t> frames;  // the frames wanted (empty: all); the run stops after the last
    // No frame is wanted (`--frames none`): the run goes to the end, and
    // frame sampling leaves every frame no representative needs unrendered.
    bool no_frames = false;
    bool allow_unsupported = false;
    // Host threads for the functional work (0: the host's cores). Results
    // are the same at any count.
    uint32_t threads = 1;
    // SNAPSHOT packets after these calls (an apitrace trace only), to the frame sink.
    trace::CallSet snapshots;
    func::FrameSink* frame_sink = nullptr;  // every frame as it is presented, and the snapshots
    std::optional<gpu::TimelineOptions> timeline;
    // Told the number of frames once the first pass has counted them (timed runs).
    std::function<void(size_t)> on_frame_count;
    // Shown the GPU once it is built, before it runs (for --topology).
    std::function<void(const gpu::Gpu&)> on_built;
    // report.json's path, to write it while the run goes (ReportStream) and
    // let go of each frame's draws once written, so that memory does not
    // grow with the trace. Not with a timeline, which needs every draw at
    // the end (the report is then written at the end, as without a path).
    std::string report;
};

class Simulation {
  public:
    // Errors (naming the option) for combinations that cannot run.
    explicit Simulation(SimulationOptions o);
    ~Simulation();
    void run();

    const config::GpuParams& params() const { return params_; }
    const func::FunctionalGpu& functional() const { return *functional_; }
    const gpu::Gpu* timing() const { return timing_.get(); }  // null at the functional level
    const driver::DriverStats& driver_stats() const { return driver_stats_; }
    // report.json (docs/report-schema.md).
    // The report in memory (without `with_draws`, the frames leave out their
    // draws), or written to a file one frame at a time.
    nlohmann::json report(bool with_draws = true) const;
    // To `path`, or, given SimulationOptions::report, to that path
    // (the path argument must then be the same).
    void write_report(const std::string& path) const;
    RunInfo run_info() const;
    void write_timeline(const std::string& path) const;

  private:
    SimulationOptions o_;
    config::GpuParams params_;
    std::unique_ptr<func::FunctionalGpu> functional_;
    std::unique_ptr<gpu::Gpu> timing_;
    gpu::FrameClusters clusters_;
    std::vector<uint32_t> unrendered_;  // frames timing-only sampling did not render
    driver::DriverStats driver_stats_;
    std::unique_ptr<ReportStream> stream_;
    void stream_frames();  // the frames final so far, and their draws let go
    void plan_rendering(const gpu::FrameDependencies& deps);
};

}  // namespace gpusim::app
