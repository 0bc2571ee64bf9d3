# The embedded default GPU (what `gpusim run` uses without --config): a
# mid-range part, four unified cores at 1 GHz, 512 KiB of L2 and four GDDR6
# channels (112 GB/s). Every parameter not named here keeps the default that
# `gpusim config --list` prints; a test checks that this file and the
# compiled-in defaults agree.
gpu:
  name: default
  cores: 4
  core_clock_mhz: 1000
dram:
  preset: gddr6-14000
  channels: 4
