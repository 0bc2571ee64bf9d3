# A mobile-class GPU: two cores at 800 MHz with 16-wide warps, 256 KiB of L2
# and a 64-bit LPDDR4-3200 interface (four x16 channels, 25.6 GB/s).
gpu:
  name: mobile
  cores: 2
  warp_width: 16
  warps_per_core: 32
  registers_per_core: 32768
  core_clock_mhz: 800
shader:
  alu_lanes: 16
  sfu_lanes: 4
  interp_lanes: 8
tex:
  texels_per_clock: 8
  l1:
    size_kb: 8
rop:
  pixels_per_clock: 4
  blend_pixels_per_clock: 2
  color_cache_kb: 8
  depth_cache_kb: 8
raster:
  quads_per_clock: 2
l2:
  size_kb: 256
dram:
  preset: lpddr4-3200
  channels: 4
