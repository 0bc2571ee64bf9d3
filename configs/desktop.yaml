# A desktop-class GPU: sixteen cores at 1.5 GHz, 4 MiB of L2 and a 256-bit
# GDDR6 interface (sixteen x16 channels at 14 Gb/s, 448 GB/s).
gpu:
  name: desktop
  cores: 16
  warps_per_core: 48
  core_clock_mhz: 1500
tex:
  texels_per_clock: 32
  l1:
    size_kb: 32
rop:
  pixels_per_clock: 32
  blend_pixels_per_clock: 16
  color_cache_kb: 64
  depth_cache_kb: 64
raster:
  quads_per_clock: 8
  triangles_per_clock: 2
  hiz_quads_per_clock: 64
  early_z_quads_per_clock: 16
l2:
  size_kb: 4096
  requests_per_clock: 8
  mshrs: 256
dram:
  preset: gddr6-14000
  channels: 16
