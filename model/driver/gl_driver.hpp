#pragma once

// The GL ES "driver": it replays the calls of an apitrace capture against a
// state tracker, allocates every buffer, texture and render target in the
// simulated GPU address space, compiles programs with the shader front end,
// and emits the GPU command stream (gcs/packets.hpp).
//
// A call that could change what is drawn and that the driver does not
// implement stops the run with an Error naming the call, its number and its
// arguments, unless DriverOptions::allow_unsupported turns that into a
// counted warning.

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "gcs/packets.hpp"
#include "gcs/stream.hpp"
#include "shader/frontend.hpp"
#include "trace/callset.hpp"
#include "trace/value.hpp"

namespace gpusim::driver {

struct DriverOptions {
    bool allow_unsupported = false;
    gcs::TileShape tile{8, 8};
    // After each of these calls, a SNAPSHOT of the framebuffer bound for
    // drawing (its first draw buffer), or for a present of the frame presented.
    trace::CallSet snapshots;
};

inline constexpr size_t kClients = static_cast<size_t>(gcs::Client::Count);
using ClientBytes = std::array<uint64_t, kClients>;

struct FrameStats {
    uint64_t first_call = 0, last_call = 0;
    uint64_t calls = 0;
    uint32_t draws = 0, clears = 0;
    uint64_t vertices = 0;       // vertices submitted (indices for indexed draws)
    uint64_t primitives = 0;     // primitives submitted, from the draw modes and counts
    uint64_t state_changes = 0;  // register writes that changed a value
    uint64_t texture_binds = 0;  // sampler slots whose texture descriptor changed
    ClientBytes upload_bytes{};  // bytes written into GPU memory, per client
};

struct UnsupportedCall {
    uint64_t count = 0;
    uint64_t first_call = 0;
    std::string first_text;  // the first occurrence with its arguments
    std::string why;
};

struct RenderTargetInfo {
    uint32_t width = 0, height = 0;
    gcs::Format format = gcs::Format::None;
};

struct ProgramInfo {
    uint32_t gpu_id = 0;
    uint32_t app_id = 0;
    uint64_t link_call = 0;
    std::vector<std::string> shaders;  // "shader 2 (vertex)"
    size_t uniforms = 0, samplers = 0, attributes = 0;
    uint32_t uniform_block_bytes = 0;
};

struct DriverStats {
    std::vector<FrameStats> frames;  // one per eglSwapBuffers
    FrameStats tail;                 // calls after the last swap
    uint64_t calls = 0;
    uint64_t shaders_compiled = 0;
    std::vector<ProgramInfo> programs;
    std::map<std::string, RenderTargetInfo> render_targets;
    std::map<std::string, UnsupportedCall> unsupported;
    std::map<std::string, uint64_t> gl_errors;  // invalid calls ignored, as GL ignores them
    // Draws whose results GL leaves undefined but does not reject (an active
    // uniform block with no buffer bound, GL 4.6 §7.6.3: read as zeros here).
    std::map<std::string, uint64_t> undefined;
    ClientBytes upload_bytes{};
    uint64_t gpu_memory_peak = 0;
    // Snapshots asked for at calls with nothing to capture (no current
    // context, no draw buffer, an incomplete framebuffer), as glretrace warns.
    std::vector<uint64_t> snapshots_missed;
    // Surfaces and contexts the trace used without creating (a trimmed
    // trace's), made on first use as glretrace makes them.
    uint64_t surfaces_made_on_demand = 0, contexts_made_on_demand = 0;
};

class GlDriver {
  public:
    GlDriver(gcs::PacketSink& sink, DriverOptions options = {});
    ~GlDriver();
    GlDriver(const GlDriver&) = delete;
    GlDriver& operator=(const GlDriver&) = delete;

    void call(const trace::Call& c);
    // The end of the trace.
    void finish();
    const DriverStats& stats() const;

    // For tests: the default uniform block bytes of an application program,
    // and our uniform location for a trace location.
    const std::vector<uint8_t>* uniform_storage(uint32_t app_program) const;
    const std::vector<int32_t>* sampler_units(uint32_t app_program) const;
    const shader::ProgramInterface* program_interface(uint32_t app_program) const;
    // The bytes last written to a buffer object (mirrors GPU memory).
    std::vector<uint8_t> buffer_contents(uint32_t app_buffer) const;

  private:
    std::unique_ptr<class Driver> impl_;
};

// Replays a whole trace file through a driver into `sink`. `on_frame` is
// called after each frame's PRESENT with the frame number.
// Replays a whole trace through a driver, reading it as a stream (memory
// follows the driver's state, not the trace's size); on_frame(frame,
// compressed bytes read) after each frame ends.
DriverStats replay_trace(const std::string& path, gcs::PacketSink& sink,
                         const DriverOptions& options,
                         const std::function<void(uint32_t, uint64_t)>& on_frame = {});

// A sink that drops packets (for `gpusim info`).
class NullSink final : public gcs::PacketSink {
  public:
    void packet(gcs::Packet&&) override {}
};

}  // namespace gpusim::driver
