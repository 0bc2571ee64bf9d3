#pragma once

// The command processor's and the copy engine's parameters.

#include <cstdint>

namespace gpusim::gpu {

struct CommandProcessorParams {
    uint32_t packet_cycles = 4;    // per packet decoded
    uint32_t draw_cycles = 50;     // to launch a draw
    uint32_t prefetch_lines = 8;   // command-stream lines kept in flight
    uint32_t line_bytes = 64;      // the L2's line
    uint32_t draws_in_flight = 1;  // draws in the pipe at once
};

struct CopyEngineParams {
    uint32_t bytes_per_clock = 64;         // uploads, surface copies, mipmap generation
    uint32_t clear_pixels_per_clock = 32;  // clears write whole lines at this rate
    uint32_t line_bytes = 64;
};

}  // namespace gpusim::gpu
