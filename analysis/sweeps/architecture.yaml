# An architecture sweep over three committed captures with different
# bottlenecks: shader cores, DRAM standard and texture L1 size, 3 x 3 x 3
# points per trace (81 jobs; about two minutes on 2 cores at approximate).
#   ./build/gpusim sweep analysis/sweeps/architecture.yaml -o sweep-out
#   /usr/bin/python3 analysis/sweep_report.py sweep-out
traces:
  - traces/glmark2/terrain.trace
  - traces/glmark2/shading-shading_phong.trace
  - traces/glmark2/texture-texture-filter_linear.trace
grid:
  gpu.cores: [2, 4, 8]
  dram.preset: [lpddr4-3200, gddr5-7000, gddr6-14000]
  tex.l1.size_kb: [8, 16, 32]
fidelity: approximate
frames: 1-2
