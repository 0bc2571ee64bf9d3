#include "config/gpu_params.hpp"

#include <fmt/format.h>

#include <cctype>
#include <limits>
#include <sstream>

#include "common/error.hpp"

namespace gpusim::config {

namespace {

uint32_t checked(int64_t v, const char* key) {
    if (v < 0 || v > int64_t(std::numeric_limits<uint32_t>::max()))
        fail("config: '{}' is out of range ({})", key, v);
    return uint32_t(v);
}

mem::Replacement replacement(Replacement r) {
    return r == Replacement::Fifo ? mem::Replacement::FIFO : mem::Replacement::LRU;
}

gpu::CacheParams cache(int64_t kb, int64_t ways, int64_t line, Replacement policy, uint32_t latency,
                       uint32_t ports, int64_t mshrs, gcs::Client owner) {
    gpu::CacheParams p;
    p.geometry = {uint32_t(kb * 1024), uint32_t(ways), uint32_t(line), replacement(policy)};
    p.latency = latency;
    p.ports = ports;
    p.mshrs = uint32_t(mshrs);
    p.owner = owner;
    return p;
}

// The small caches next to a block (L1s, the ROP's) answer a hit in one
// cycle and take four lookups a cycle; only the L2's are parameters.
constexpr uint32_t kNearLatency = 1, kNearPorts = 4;

}  // namespace

dram::Params dram_params(const GpuConfig& c) {
    dram::Params p;
    dram::Organization& o = p.org;
    o.channels = checked(c.dram_channels, "dram.channels");
    o.ranks = checked(c.dram_ranks, "dram.ranks");
    o.bank_groups = checked(c.dram_bank_groups, "dram.bank_groups");
    o.banks_per_group = checked(c.dram_banks_per_group, "dram.banks_per_group");
    o.rows = checked(c.dram_rows, "dram.rows");
    o.columns = checked(c.dram_columns, "dram.columns");
    o.bus_bits = checked(c.dram_bus_bits, "dram.bus_bits");
    o.burst_length = checked(c.dram_burst_length, "dram.burst_length");
    o.transfers_per_clock = checked(c.dram_transfers_per_clock, "dram.transfers_per_clock");
    o.tck_ps = c.dram_tck_ps;
    o.refresh = c.dram_refresh;
    o.queue_entries = checked(c.dram_queue_entries, "dram.queue_entries");
    o.write_high = checked(c.dram_write_high, "dram.write_drain_high");
    o.write_low = checked(c.dram_write_low, "dram.write_drain_low");
    o.open_page = c.dram_page_policy == PagePolicy::Open;

    auto pow2 = [](uint64_t v) { return v && !(v & (v - 1)); };
    for (auto [v, key] : {std::pair{o.channels, "dram.channels"},
                          {o.ranks, "dram.ranks"},
                          {o.bank_groups, "dram.bank_groups"},
                          {o.banks_per_group, "dram.banks_per_group"},
                          {o.rows, "dram.rows"},
                          {o.columns, "dram.columns"},
                          {o.bus_bits, "dram.bus_bits"},
                          {o.burst_length, "dram.burst_length"}})
        if (!pow2(v)) fail("config: '{}' must be a power of two, not {}", key, v);
    if (o.bus_bits < 8) fail("config: 'dram.bus_bits' must be at least 8, not {}", o.bus_bits);
    if (o.burst_length % o.transfers_per_clock)
        fail(
            "config: 'dram.burst_length' ({}) must be a multiple of 'dram.transfers_per_clock' "
            "({})",
            o.burst_length, o.transfers_per_clock);
    if (o.columns < o.burst_length)
        fail("config: 'dram.columns' ({}) must be at least 'dram.burst_length' ({})", o.columns,
             o.burst_length);
    if (o.write_low >= o.write_high || o.write_high > o.queue_entries)
        fail(
            "config: need dram.write_drain_low ({}) < dram.write_drain_high ({}) <= "
            "dram.queue_entries ({})",
            o.write_low, o.write_high, o.queue_entries);

    // "ro,ba,bg,ra,co,ch": most significant first.
    std::stringstream ss(c.dram_address_mapping);
    std::string f;
    uint32_t seen = 0;
    while (std::getline(ss, f, ',')) {
        while (!f.empty() && std::isspace(uint8_t(f.back()))) f.pop_back();
        while (!f.empty() && std::isspace(uint8_t(f.front()))) f.erase(f.begin());
        dram::Field fld;
        if (f == "ro")
            fld = dram::Field::Row;
        else if (f == "ra")
            fld = dram::Field::Rank;
        else if (f == "bg")
            fld = dram::Field::BankGroup;
        else if (f == "ba")
            fld = dram::Field::Bank;
        else if (f == "ch")
            fld = dram::Field::Channel;
        else if (f == "co")
            fld = dram::Field::Column;
        else
            fail(
                "config: 'dram.address_mapping' field '{}' is not one of ro, ra, bg, ba, ch, co "
                "(in '{}')",
                f, c.dram_address_mapping);
        if (seen & (1u << uint32_t(fld)))
            fail("config: 'dram.address_mapping' names '{}' twice", f);
        seen |= 1u << uint32_t(fld);
        o.mapping.push_back(fld);
    }
    if (seen != 0x3f)
        fail(
            "config: 'dram.address_mapping' must name each of ro, ra, bg, ba, ch, co once, not "
            "'{}'",
            c.dram_address_mapping);

    dram::Timing& t = p.t;
    t.cl = checked(c.dram_cl, "dram.cl");
    t.cwl = checked(c.dram_cwl, "dram.cwl");
    t.rcd = checked(c.dram_trcd, "dram.trcd");
    t.rp = checked(c.dram_trp, "dram.trp");
    t.ras = checked(c.dram_tras, "dram.tras");
    t.rc = checked(c.dram_trc, "dram.trc");
    t.rrd_s = checked(c.dram_trrd_s, "dram.trrd_s");
    t.rrd_l = checked(c.dram_trrd_l, "dram.trrd_l");
    t.ccd_s = checked(c.dram_tccd_s, "dram.tccd_s");
    t.ccd_l = checked(c.dram_tccd_l, "dram.tccd_l");
    t.faw = checked(c.dram_tfaw, "dram.tfaw");
    t.wr = checked(c.dram_twr, "dram.twr");
    t.wtr_s = checked(c.dram_twtr_s, "dram.twtr_s");
    t.wtr_l = checked(c.dram_twtr_l, "dram.twtr_l");
    t.rtp = checked(c.dram_trtp, "dram.trtp");
    t.refi = checked(c.dram_trefi, "dram.trefi");
    t.rfc = checked(c.dram_trfc, "dram.trfc");
    t.rtrs = checked(c.dram_trtrs, "dram.trtrs");
    t.burst = o.burst_length / o.transfers_per_clock;
    if (t.rc < t.ras + t.rp)
        fail("config: 'dram.trc' ({}) must be at least dram.tras + dram.trp ({})", t.rc,
             t.ras + t.rp);
    if (t.ccd_s < t.burst)
        fail("config: 'dram.tccd_s' ({}) is shorter than a burst on the bus ({} tCK)", t.ccd_s,
             t.burst);
    if (o.refresh && t.refi <= t.rfc)
        fail("config: 'dram.trefi' ({}) must exceed 'dram.trfc' ({})", t.refi, t.rfc);
    return p;
}

func::PipelineConfig pipeline_params(const GpuConfig& c) {
    func::PipelineConfig p;
    p.warp_width = uint32_t(c.warp_width);
    p.subpixel_bits = uint32_t(c.subpixel_bits);
    p.guard_band = float(c.guard_band);
    p.vertex_cache = uint32_t(c.vf_cache_entries);
    p.aniso = c.tex_aniso_filter == AnisoFilter::Probes ? func::AnisoFilter::Probes
                                                        : func::AnisoFilter::Ewa;
    return p;
}

GpuParams build(const GpuConfig& c) {
    GpuParams g;
    g.name = c.name;
    g.core_clock_mhz = c.core_clock_mhz;
    g.cores = uint32_t(c.cores);
    g.fidelity = c.fidelity;
    g.sampling = c.sampling;
    g.sample_frames = uint32_t(c.sample_frames);
    const uint32_t line = uint32_t(c.l2_line);

    g.cp = {uint32_t(c.cp_packet_cycles), uint32_t(c.cp_draw_cycles), uint32_t(c.cp_prefetch_lines),
            line, uint32_t(c.cp_draws_in_flight)};
    g.copy = {uint32_t(c.copy_bytes_per_clock), uint32_t(c.rop_pixels_per_clock) * 4, line};
    g.vertex_fetch = {uint32_t(c.vf_attributes_per_clock), uint32_t(c.vf_batches_in_flight),
                      cache(c.vtx_l1_kb, c.vtx_l1_ways, c.l2_line, c.vtx_l1_replacement,
                            kNearLatency, kNearPorts, c.vtx_l1_mshrs, gcs::Client::Vertex)};
    g.tessellator = {c.ts_points_per_clock, c.ts_primitives_per_clock, uint32_t(c.ts_patch_buffer),
                     uint32_t(c.ts_output_buffer)};
    g.geometry = {c.gs_primitives_per_clock, uint32_t(c.gs_warps_in_flight)};
    g.clip = {c.pa_primitives_per_clock, line};
    g.raster = {c.rs_triangles_per_clock, uint32_t(c.rs_quads_per_clock),
                uint32_t(c.rs_hiz_quads_per_clock), uint32_t(c.rs_early_z_quads_per_clock),
                uint32_t(c.queue_depth)};
    g.rop = {uint32_t(c.rop_pixels_per_clock), uint32_t(c.rop_blend_pixels_per_clock),
             uint32_t(c.queue_depth), uint32_t(c.rop_warps_in_flight)};

    gpu::ShaderCoreParams& k = g.core;
    k.warp_width = uint32_t(c.warp_width);
    k.warps = uint32_t(c.warps_per_core);
    k.registers = uint32_t(c.registers_per_core);
    k.issue_width = uint32_t(c.issue_width);
    k.scheduler = c.scheduler;
    k.alu_latency = uint32_t(c.alu_latency);
    k.alu_lanes = uint32_t(c.alu_lanes);
    k.sfu_latency = uint32_t(c.sfu_latency);
    k.sfu_lanes = uint32_t(c.sfu_lanes);
    k.interp_latency = uint32_t(c.interp_latency);
    k.interp_lanes = uint32_t(c.interp_lanes);
    k.branch_latency = uint32_t(c.branch_latency);
    k.uniform_latency = uint32_t(c.uniform_latency);
    k.local_latency = uint32_t(c.local_latency);
    k.warp_launch_cycles = uint32_t(c.warp_launch_cycles);
    k.quantum_cycles = uint32_t(c.quantum_cycles);
    k.queue_depth = uint32_t(c.queue_depth);

    g.texture = {uint32_t(c.tex_texels_per_clock), uint32_t(c.tex_latency),
                 cache(c.tex_l1_kb, c.tex_l1_ways, c.tex_l1_line, c.tex_l1_replacement,
                       kNearLatency, kNearPorts, c.tex_l1_mshrs, gcs::Client::Texture)};
    g.l2 = cache(c.l2_kb, c.l2_ways, c.l2_line, c.l2_replacement, uint32_t(c.l2_latency),
                 uint32_t(c.l2_ports), c.l2_mshrs, gcs::Client::Other);
    g.color_cache =
        cache(c.rop_color_cache_kb, c.rop_cache_ways, c.l2_line, c.rop_cache_replacement,
              kNearLatency, kNearPorts, c.rop_cache_mshrs, gcs::Client::Color);
    g.depth_cache =
        cache(c.rop_depth_cache_kb, c.rop_cache_ways, c.l2_line, c.rop_cache_replacement,
              kNearLatency, kNearPorts, c.rop_cache_mshrs, gcs::Client::Depth);
    g.adaptive = {c.adaptive_dram, c.adaptive_mshr, c.adaptive_conflicts, c.adaptive_latency};
    g.dram = dram_params(c);
    g.functional = pipeline_params(c);
    return g;
}

}  // namespace gpusim::config
