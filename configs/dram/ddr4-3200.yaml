# DDR4-3200AA (22-22-22), 8 Gb x8 devices, one 64-bit channel per DIMM.
# JESD79-4: tCK 0.625 ns; values in tCK, from the standard's ns figures
# rounded up (tREFI rounded down, as it is a maximum interval).
dram:
  tck_ps: 625
  channels: 1
  ranks: 1
  bank_groups: 4
  banks_per_group: 4
  rows: 65536
  columns: 1024
  bus_bits: 64
  burst_length: 8
  transfers_per_clock: 2
  cl: 22
  cwl: 16
  trcd: 22        # 13.75 ns
  trp: 22         # 13.75 ns
  tras: 52        # 32 ns
  trc: 74         # tRAS + tRP
  trrd_s: 4       # max(4 nCK, 2.5 ns)
  trrd_l: 8       # max(4 nCK, 4.9 ns)
  tccd_s: 4
  tccd_l: 8       # max(5 nCK, 5 ns)
  tfaw: 34        # 21 ns (1 KB page)
  twr: 24         # 15 ns
  twtr_s: 4       # max(2 nCK, 2.5 ns)
  twtr_l: 12      # max(4 nCK, 7.5 ns)
  trtp: 12        # max(4 nCK, 7.5 ns)
  trefi: 12480    # 7.8 us
  trfc: 560       # 350 ns (8 Gb)
  trtrs: 2
