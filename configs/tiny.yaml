# A tiny GPU for tests: one core, small caches, one LPDDR4 channel. Small
# enough that every block's limits show on a small trace.
gpu:
  name: tiny
  cores: 1
  warps_per_core: 8
  registers_per_core: 8192
  core_clock_mhz: 500
tex:
  l1:
    size_kb: 2
    mshrs: 4
vertex:
  l1:
    size_kb: 1
rop:
  color_cache_kb: 2
  depth_cache_kb: 2
l2:
  size_kb: 32
  mshrs: 16
dram:
  preset: lpddr4-3200
  channels: 1
