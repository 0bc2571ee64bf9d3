# LPDDR4-3200, 8 Gb per x16 channel, 8 banks, BL16. JESD209-4: tCK 0.625 ns;
# RL and WL from write-latency set A without DBI. No bank groups, so the _S
# and _L timings are equal. Four channels make a 64-bit mobile interface.
dram:
  tck_ps: 625
  channels: 4
  ranks: 1
  bank_groups: 1
  banks_per_group: 8
  rows: 65536
  columns: 1024
  bus_bits: 16
  burst_length: 16
  transfers_per_clock: 2
  cl: 28          # RL
  cwl: 14         # WL
  trcd: 29        # max(18 ns, 4 nCK)
  trp: 29         # tRPpb, max(18 ns, 4 nCK)
  tras: 68        # max(42 ns, 3 nCK)
  trc: 97         # tRAS + tRPpb
  trrd_s: 16      # max(10 ns, 4 nCK)
  trrd_l: 16
  tccd_s: 8       # BL/2
  tccd_l: 8
  tfaw: 64        # 40 ns
  twr: 29         # max(18 ns, 6 nCK)
  twtr_s: 16      # max(10 ns, 8 nCK)
  twtr_l: 16
  trtp: 12        # max(7.5 ns, 8 nCK)
  trefi: 6246     # 3.904 us
  trfc: 448       # tRFCab 280 ns (8 Gb)
  trtrs: 2
