# The committed suite's regression goldens: `gpusim regress` runs every
# capture in traces/manifest.tsv at the default config and the approximate
# level (and again with one draw in the pipe at a time), plus two runs at
# the detailed level, and compares each frame's
# pixels, its Mesa verdict, its cycles and DRAM bytes, and every block's busy
# cycles with suite.golden.json. After a deliberate model change:
#   ./build/gpusim regress --update     (and commit the new goldens)
root: ../..
golden: suite.golden.json
tolerance:
  cycles: 0.001
  dram_bytes: 0.001
  busy: 0.001
runs:
  - suite: traces/manifest.tsv
    config: default
    fidelity: approximate
  # One draw in the pipe at a time (the command processor before
  # cp.draws_in_flight): when this run was added its goldens were the
  # default run's from before draws overlapped, byte for byte; later model
  # changes (the ROP's warps in flight, depth-only passes) moved both runs.
  - suite: traces/manifest.tsv
    config: default
    fidelity: approximate
    set: [cp.draws_in_flight=1]
    name: in-order
  - trace: traces/glmark2/terrain.trace
    reference: traces/glmark2/terrain
    fidelity: detailed
  - trace: traces/glmark2/texture-texture-filter_mipmap.trace
    reference: traces/glmark2/texture-texture-filter_mipmap
    config: mobile
    fidelity: detailed
