#pragma once

// The parameters of every block of the GPU, built from a GpuConfig: each
// block takes its own struct (declared in its folder, gpu/<block>/params.hpp),
// so no block reads the flat config or compares a config choice's name.

#include <string>

#include "config/config.hpp"
#include "dram/dram.hpp"
#include "func/pipeline_config.hpp"
#include "gpu/cache/params.hpp"
#include "gpu/clip/params.hpp"
#include "gpu/cp/params.hpp"
#include "gpu/geometry/params.hpp"
#include "gpu/policy/params.hpp"
#include "gpu/raster/params.hpp"
#include "gpu/rop/params.hpp"
#include "gpu/shader_core/params.hpp"
#include "gpu/tessellator/params.hpp"
#include "gpu/texture/params.hpp"
#include "gpu/vertex_fetch/params.hpp"

namespace gpusim::config {

struct GpuParams {
    std::string name;
    double core_clock_mhz = 1000;
    uint32_t cores = 4;
    Fidelity fidelity = Fidelity::Approximate;
    Sampling sampling = Sampling::None;
    uint32_t sample_frames = 0;  // frame sampling: clusters (0: one per 20 frames)
    gpu::CommandProcessorParams cp;
    gpu::CopyEngineParams copy;
    gpu::VertexFetchParams vertex_fetch;
    gpu::TessellatorParams tessellator;
    gpu::GeometryParams geometry;
    gpu::PrimitiveAssemblyParams clip;
    gpu::RasterizerParams raster;
    gpu::RopParams rop;
    gpu::ShaderCoreParams core;
    gpu::TextureUnitParams texture;
    gpu::CacheParams l2, color_cache, depth_cache;
    gpu::AdaptiveParams adaptive;
    dram::Params dram;
    func::PipelineConfig functional;  // the functional model's part of the config
};

// Every block's parameters; Error on an impossible DRAM combination.
GpuParams build(const GpuConfig& c);
// The config's dram.* parameters; Error (naming the key) on an impossible combination.
dram::Params dram_params(const GpuConfig& c);
// The functional model's parameters (frames depend only on these).
func::PipelineConfig pipeline_params(const GpuConfig& c);

}  // namespace gpusim::config
