#pragma once

// The GPU configuration: every parameter declared once, below, with its
// type, default, unit, range and description. Configs are YAML files
// (nested maps or dotted keys, e.g. `gpu: {cores: 8}` or `gpu.cores: 8`);
// `--set key=value` overrides any parameter. An unknown key, a value of the
// wrong type or out of range is an Error naming the file (or --set) and the
// key. `gpusim config --list` prints this table.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "config/choice.hpp"

namespace gpusim::config {

// X(field, key, type, default, unit, min, max, description)
//   type: int, real, flag, text or choice (an enum of config/choice.hpp,
//   parsed and checked against its names here; the model compares the enum).
#define GPUSIM_CONFIG_PARAMS(X)                                                                    \
    X(name, "gpu.name", text, "default", "", 0, 0, "a name for reports")                           \
    X(core_clock_mhz, "gpu.core_clock_mhz", real, 1000.0, "MHz", 1, 10000,                         \
      "shader core and fixed-function clock")                                                      \
    X(cores, "gpu.cores", int, 4, "cores", 1, 256, "unified shader cores")                         \
    X(warp_width, "gpu.warp_width", int, 32, "lanes", 4, 64, "lanes per warp (a multiple of 4)")   \
    X(warps_per_core, "gpu.warps_per_core", int, 32, "warps", 1, 256, "warp slots per core")       \
    X(registers_per_core, "gpu.registers_per_core", int, 65536, "registers", 256, 16777216,        \
      "32-bit registers per core (one per lane of each warp register); limits resident warps")     \
    X(issue_width, "gpu.issue_width", int, 1, "instructions/cycle", 1, 8,                          \
      "warp instructions issued per core clock")                                                   \
    X(scheduler, "gpu.scheduler", choice, Scheduler::Gto, "", 0, 0,                                \
      "warp scheduler: lrr (loose round robin) or gto (greedy then oldest)")                       \
    X(alu_latency, "shader.alu_latency", int, 4, "cycles", 1, 1000, "ALU result latency")          \
    X(alu_lanes, "shader.alu_lanes", int, 32, "lanes/cycle", 1, 1024, "ALU throughput per core")   \
    X(sfu_latency, "shader.sfu_latency", int, 16, "cycles", 1, 1000,                               \
      "transcendental (SFU) result latency")                                                       \
    X(sfu_lanes, "shader.sfu_lanes", int, 8, "lanes/cycle", 1, 1024, "SFU throughput per core")    \
    X(interp_latency, "shader.interp_latency", int, 8, "cycles", 1, 1000,                          \
      "varying interpolation latency")                                                             \
    X(interp_lanes, "shader.interp_lanes", int, 16, "lanes/cycle", 1, 1024,                        \
      "interpolation throughput per core")                                                         \
    X(branch_latency, "shader.branch_latency", int, 2, "cycles", 1, 1000,                          \
      "branch and mask update latency")                                                            \
    X(uniform_latency, "shader.uniform_latency", int, 8, "cycles", 1, 1000,                        \
      "uniform (constant cache) load latency")                                                     \
    X(local_latency, "shader.local_latency", int, 20, "cycles", 1, 1000,                           \
      "register-array access latency")                                                             \
    X(warp_launch_cycles, "shader.warp_launch_cycles", int, 4, "cycles", 0, 1000,                  \
      "cycles to set up a warp")                                                                   \
    X(cp_packet_cycles, "cp.packet_cycles", int, 4, "cycles", 0, 10000,                            \
      "command processor cycles per packet")                                                       \
    X(cp_draw_cycles, "cp.draw_cycles", int, 50, "cycles", 0, 100000,                              \
      "command processor cycles to launch a draw")                                                 \
    X(vf_attributes_per_clock, "vertex.attributes_per_clock", int, 4, "attributes/cycle", 1, 256,  \
      "vertex fetch throughput")                                                                   \
    X(vf_cache_entries, "vertex.cache_entries", int, 32, "vertices", 0, 4096,                      \
      "post-transform vertex cache (FIFO)")                                                        \
    X(vf_batches_in_flight, "vertex.batches_in_flight", int, 4, "batches", 1, 256,                 \
      "vertex batches whose attribute fetches may be outstanding at once")                         \
    X(ts_points_per_clock, "tessellator.domain_points_per_clock", real, 1.0, "points/cycle", 0.01, \
      64, "domain points the tessellator generates per cycle")                                     \
    X(ts_primitives_per_clock, "tessellator.primitives_per_clock", real, 1.0, "primitives/cycle",  \
      0.01, 64, "primitives the tessellator emits per cycle")                                      \
    X(ts_patch_buffer, "tessellator.patch_buffer", int, 16, "patches", 1, 4096,                    \
      "output patches of control warps in flight or waiting for the tessellator")                  \
    X(ts_output_buffer, "tessellator.output_buffer", int, 256, "primitives", 1, 65536,             \
      "generated primitives waiting for primitive assembly")                                       \
    X(gs_primitives_per_clock, "geometry.primitives_per_clock", real, 1.0, "primitives/cycle",     \
      0.01, 64, "input primitives the geometry front end gathers into warps per cycle")            \
    X(gs_warps_in_flight, "geometry.warps_in_flight", int, 8, "warps", 1, 4096,                    \
      "geometry warps sent to the cores and not yet taken by primitive assembly")                  \
    X(pa_primitives_per_clock, "clip.primitives_per_clock", real, 1.0, "primitives/cycle", 0.01,   \
      64, "primitive assembly, clipping and culling throughput")                                   \
    X(guard_band, "clip.guard_band", real, 8.0, "w", 1, 1e6,                                       \
      "x/y extent beyond which primitives are clipped")                                            \
    X(rs_triangles_per_clock, "raster.triangles_per_clock", real, 1.0, "triangles/cycle", 0.01,    \
      64, "triangle setup throughput")                                                             \
    X(rs_quads_per_clock, "raster.quads_per_clock", int, 4, "quads/cycle", 1, 256,                 \
      "traversal throughput")                                                                      \
    X(rs_hiz_quads_per_clock, "raster.hiz_quads_per_clock", int, 16, "quads/cycle", 1, 1024,       \
      "hierarchical-Z test throughput")                                                            \
    X(rs_early_z_quads_per_clock, "raster.early_z_quads_per_clock", int, 4, "quads/cycle", 1,      \
      1024, "early depth/stencil test throughput")                                                 \
    X(subpixel_bits, "raster.subpixel_bits", int, 8, "bits", 1, 12,                                \
      "fixed-point subpixel precision")                                                            \
    X(tex_texels_per_clock, "tex.texels_per_clock", int, 16, "texels/cycle", 1, 1024,              \
      "texel filtering throughput per core (trilinear takes twice the texels of bilinear)")        \
    X(tex_aniso_filter, "tex.aniso_filter", choice, AnisoFilter::Ewa, "", 0, 0,                    \
      "anisotropic filter: ewa (Heckbert's elliptical weighted average over the footprint, as "    \
      "Mesa's softpipe and "                                                                       \
      "llvmpipe) or probes (up to max-anisotropy trilinear probes along the major axis, as GPUs "  \
      "approximate it)")                                                                           \
    X(tex_latency, "tex.latency", int, 40, "cycles", 1, 10000,                                     \
      "texture pipeline latency on an L1 hit")                                                     \
    X(tex_l1_kb, "tex.l1.size_kb", int, 16, "KiB", 1, 65536, "texture L1 cache per core")          \
    X(tex_l1_ways, "tex.l1.ways", int, 4, "ways", 1, 64, "texture L1 associativity")               \
    X(tex_l1_line, "tex.l1.line_bytes", int, 64, "bytes", 16, 1024, "texture L1 line size")        \
    X(tex_l1_mshrs, "tex.l1.mshrs", int, 16, "misses", 1, 4096, "texture L1 outstanding misses")   \
    X(tex_l1_replacement, "tex.l1.replacement", choice, Replacement::Lru, "", 0, 0,                \
      "texture L1 replacement policy: lru or fifo")                                                \
    X(vtx_l1_kb, "vertex.l1.size_kb", int, 8, "KiB", 1, 65536, "vertex and index L1 cache")        \
    X(vtx_l1_ways, "vertex.l1.ways", int, 4, "ways", 1, 64, "vertex L1 associativity")             \
    X(vtx_l1_mshrs, "vertex.l1.mshrs", int, 32, "misses", 1, 4096, "vertex L1 outstanding misses") \
    X(vtx_l1_replacement, "vertex.l1.replacement", choice, Replacement::Lru, "", 0, 0,             \
      "vertex L1 replacement policy: lru or fifo")                                                 \
    X(rop_pixels_per_clock, "rop.pixels_per_clock", int, 8, "pixels/cycle", 1, 1024,               \
      "colour and depth throughput")                                                               \
    X(rop_blend_pixels_per_clock, "rop.blend_pixels_per_clock", int, 4, "pixels/cycle", 1, 1024,   \
      "throughput for blended pixels")                                                             \
    X(rop_warps_in_flight, "rop.warps_in_flight", int, 4, "warps", 1, 64,                          \
      "shaded warps whose colour and depth lines the ROP keeps outstanding at once (1: each "      \
      "warp's lines arrive before the next starts)")                                               \
    X(rop_color_cache_kb, "rop.color_cache_kb", int, 16, "KiB", 1, 65536, "ROP colour cache")      \
    X(rop_depth_cache_kb, "rop.depth_cache_kb", int, 16, "KiB", 1, 65536,                          \
      "ROP depth/stencil cache")                                                                   \
    X(rop_cache_ways, "rop.cache_ways", int, 4, "ways", 1, 64, "ROP caches' associativity")        \
    X(rop_cache_mshrs, "rop.cache_mshrs", int, 32, "misses", 1, 4096,                              \
      "ROP colour and depth caches' outstanding misses")                                           \
    X(rop_cache_replacement, "rop.cache_replacement", choice, Replacement::Lru, "", 0, 0,          \
      "ROP colour and depth caches' replacement policy: lru or fifo")                              \
    X(l2_kb, "l2.size_kb", int, 512, "KiB", 1, 1048576, "shared L2 cache")                         \
    X(l2_ways, "l2.ways", int, 16, "ways", 1, 64, "L2 associativity")                              \
    X(l2_line, "l2.line_bytes", int, 64, "bytes", 16, 1024,                                        \
      "L2 line size (and the line size of every cache)")                                           \
    X(l2_latency, "l2.latency", int, 30, "cycles", 1, 10000, "L2 hit latency (core clock)")        \
    X(l2_mshrs, "l2.mshrs", int, 64, "misses", 1, 65536, "L2 outstanding misses")                  \
    X(l2_replacement, "l2.replacement", choice, Replacement::Lru, "", 0, 0,                        \
      "L2 replacement policy: lru or fifo")                                                        \
    X(tile_width, "mem.tile_width", int, 8, "texels", 1, 256,                                      \
      "texture and surface tile width (a power of two)")                                           \
    X(tile_height, "mem.tile_height", int, 8, "texels", 1, 256,                                    \
      "texture and surface tile height (a power of two)")                                          \
    X(l2_ports, "l2.requests_per_clock", int, 2, "requests/cycle", 1, 64,                          \
      "L2 tag lookups per core clock (banks)")                                                     \
    X(cp_prefetch_lines, "cp.prefetch_lines", int, 8, "lines", 1, 1024,                            \
      "command-stream lines the command processor keeps in flight")                                \
    X(cp_draws_in_flight, "cp.draws_in_flight", int, 4, "draws", 1, 64,                            \
      "draws the command processor keeps in the pipe at once (1: each drains before the next)")    \
    X(copy_bytes_per_clock, "copy.bytes_per_clock", int, 64, "bytes/cycle", 1, 4096,               \
      "copy engine throughput (uploads, surface copies, mipmap generation)")                       \
    X(fidelity, "sim.fidelity", choice, Fidelity::Approximate, "", 0, 0,                           \
      "functional (frames only), approximate (DRAM as bandwidth and latency), detailed (DRAM "     \
      "command scheduling) "                                                                       \
      "or adaptive (approximate, detailed for the draws whose indicators call for it)")            \
    X(sampling, "sim.sampling", choice, Sampling::None, "", 0, 0,                                  \
      "none, frames (simulate cluster representatives, extrapolate the rest) or draws (one draw "  \
      "per cluster)")                                                                              \
    X(sample_frames, "sim.sample_frames", int, 0, "frames", 0, 1000000,                            \
      "frame sampling: frames simulated (clusters); 0: one per 20 frames")                         \
    X(adaptive_dram, "sim.adaptive_dram_utilisation", real, 0.3, "fraction", 0, 1,                 \
      "adaptive: a draw whose DRAM buses were busier than this runs detailed next time")           \
    X(adaptive_mshr, "sim.adaptive_mshr_stall", real, 0.2, "fraction", 0, 1,                       \
      "adaptive: a draw whose L2 was out of MSHRs for more of its time than this runs detailed "   \
      "next time")                                                                                 \
    X(adaptive_conflicts, "sim.adaptive_row_conflicts", real, 1, "fraction", 0, 1,                 \
      "adaptive: a draw run detailed whose DRAM accesses conflicted more often than this stays "   \
      "detailed (1: never; "                                                                       \
      "the approximate DRAM prices row outcomes, and on the committed suite the rate predicted "   \
      "no error)")                                                                                 \
    X(adaptive_latency, "sim.adaptive_latency", real, 1.5, "ratio", 1, 1000,                       \
      "adaptive: a draw run detailed whose DRAM reads took longer than this many unloaded row "    \
      "misses stays detailed")                                                                     \
    X(quantum_cycles, "sim.quantum_cycles", int, 64, "cycles", 1, 100000,                          \
      "how far a shader core may run ahead of simulated time before it synchronises")              \
    X(dram_preset, "dram.preset", text, "gddr6-14000", "", 0, 0,                                   \
      "DRAM standard loaded before the file's other dram.* keys: ddr4-3200, lpddr4-3200, "         \
      "gddr5-7000, gddr6-14000")                                                                   \
    X(dram_tck_ps, "dram.tck_ps", real, 571.0, "ps", 100, 100000,                                  \
      "DRAM command clock period (tCK)")                                                           \
    X(dram_channels, "dram.channels", int, 4, "channels", 1, 64, "independent DRAM channels")      \
    X(dram_ranks, "dram.ranks", int, 1, "ranks", 1, 16, "ranks per channel")                       \
    X(dram_bank_groups, "dram.bank_groups", int, 4, "groups", 1, 16,                               \
      "bank groups per rank (1: none)")                                                            \
    X(dram_banks_per_group, "dram.banks_per_group", int, 4, "banks", 1, 64,                        \
      "banks in each bank group")                                                                  \
    X(dram_rows, "dram.rows", int, 16384, "rows", 1, 1 << 24, "rows per bank")                     \
    X(dram_columns, "dram.columns", int, 2048, "columns", 1, 1 << 16,                              \
      "columns per row (bus-width units)")                                                         \
    X(dram_bus_bits, "dram.bus_bits", int, 16, "bits", 8, 1024, "data bus width of a channel")     \
    X(dram_burst_length, "dram.burst_length", int, 16, "transfers", 1, 64, "burst length (BL)")    \
    X(dram_transfers_per_clock, "dram.transfers_per_clock", int, 8, "transfers/tCK", 1, 16,        \
      "data transfers per command clock (2 for DDR4 and LPDDR4, 4 for GDDR5, 8 for GDDR6)")        \
    X(dram_cl, "dram.cl", int, 24, "tCK", 1, 1000, "read latency (CL / RL)")                       \
    X(dram_cwl, "dram.cwl", int, 6, "tCK", 0, 1000, "write latency (CWL / WL)")                    \
    X(dram_trcd, "dram.trcd", int, 26, "tCK", 1, 1000, "ACT to RD/WR (tRCD)")                      \
    X(dram_trp, "dram.trp", int, 26, "tCK", 1, 1000, "PRE to ACT (tRP)")                           \
    X(dram_tras, "dram.tras", int, 53, "tCK", 1, 1000, "ACT to PRE (tRAS)")                        \
    X(dram_trc, "dram.trc", int, 79, "tCK", 1, 2000, "ACT to ACT, same bank (tRC)")                \
    X(dram_trrd_s, "dram.trrd_s", int, 5, "tCK", 1, 1000, "ACT to ACT, other bank group (tRRD_S)") \
    X(dram_trrd_l, "dram.trrd_l", int, 6, "tCK", 1, 1000, "ACT to ACT, same bank group (tRRD_L)")  \
    X(dram_tccd_s, "dram.tccd_s", int, 2, "tCK", 1, 1000,                                          \
      "column to column, other bank group (tCCD_S)")                                               \
    X(dram_tccd_l, "dram.tccd_l", int, 3, "tCK", 1, 1000,                                          \
      "column to column, same bank group (tCCD_L)")                                                \
    X(dram_tfaw, "dram.tfaw", int, 28, "tCK", 0, 10000, "four-activate window (tFAW)")             \
    X(dram_twr, "dram.twr", int, 26, "tCK", 1, 1000,                                               \
      "write recovery, end of write data to PRE (tWR)")                                            \
    X(dram_twtr_s, "dram.twtr_s", int, 9, "tCK", 0, 1000,                                          \
      "end of write data to RD, other bank group (tWTR_S)")                                        \
    X(dram_twtr_l, "dram.twtr_l", int, 11, "tCK", 0, 1000,                                         \
      "end of write data to RD, same bank group (tWTR_L)")                                         \
    X(dram_trtp, "dram.trtp", int, 4, "tCK", 1, 1000, "RD to PRE (tRTP)")                          \
    X(dram_trefi, "dram.trefi", int, 3333, "tCK", 1, 1000000, "refresh interval (tREFI)")          \
    X(dram_trfc, "dram.trfc", int, 210, "tCK", 1, 100000, "refresh cycle time, REF to ACT (tRFC)") \
    X(dram_trtrs, "dram.trtrs", int, 2, "tCK", 0, 100,                                             \
      "rank-to-rank switch on the data bus (tRTRS)")                                               \
    X(dram_refresh, "dram.refresh", flag, true, "", 0, 1, "model all-bank refresh")                \
    X(dram_page_policy, "dram.page_policy", choice, PagePolicy::Open, "", 0, 0,                    \
      "open (rows stay open) or closed (auto-precharge)")                                          \
    X(dram_address_mapping, "dram.address_mapping", text, "ro,ba,ra,co,bg,ch", "", 0, 0,           \
      "address fields, most significant first: ro, ra, bg, ba, co, ch (burst offset below them)")  \
    X(dram_queue_entries, "dram.queue_entries", int, 32, "requests", 1, 4096,                      \
      "read queue and write queue, each")                                                          \
    X(dram_write_high, "dram.write_drain_high", int, 24, "requests", 1, 4096,                      \
      "writes queued that start a drain")                                                          \
    X(dram_write_low, "dram.write_drain_low", int, 8, "requests", 0, 4096,                         \
      "writes left when a drain stops")                                                            \
    X(queue_depth, "pipe.queue_depth", int, 16, "batches", 1, 4096,                                \
      "entries in the queues between blocks")

struct GpuConfig {
#define GPUSIM_CONFIG_FIELD_int(f, def) int64_t f = def;
#define GPUSIM_CONFIG_FIELD_real(f, def) double f = def;
#define GPUSIM_CONFIG_FIELD_flag(f, def) bool f = def;
#define GPUSIM_CONFIG_FIELD_text(f, def) std::string f = def;
#define GPUSIM_CONFIG_FIELD_choice(f, def) decltype(def) f = def;
#define GPUSIM_CONFIG_FIELD(f, key, type, def, unit, lo, hi, desc) \
    GPUSIM_CONFIG_FIELD_##type(f, def)
    GPUSIM_CONFIG_PARAMS(GPUSIM_CONFIG_FIELD)
#undef GPUSIM_CONFIG_FIELD
};

struct ParamInfo {
    std::string key, type, unit, description, default_text;
    double min = 0, max = 0;
};
const std::vector<ParamInfo>& parameters();

// The embedded defaults, a YAML file, and overrides applied in order.
GpuConfig defaults();
void load_file(GpuConfig& c, const std::string& path);
// A file path, or the name of a built-in config (configs/*.yaml, embedded).
void load(GpuConfig& c, const std::string& name_or_path);
std::vector<std::string> config_names();
// Every parameter as "key: value" lines, loadable with load_text().
std::string dump(const GpuConfig& c);
void load_text(GpuConfig& c, const std::string& yaml, const std::string& what);
void set(GpuConfig& c,
         const std::string& assignment);  // "key=value"; dram.preset=NAME loads that preset
// Every parameter and its value, for reports and for sweep keys.
std::map<std::string, std::string> values(const GpuConfig& c);

}  // namespace gpusim::config
