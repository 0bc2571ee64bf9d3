# GDDR5 at 7 Gb/s per pin, 8 Gb x32 devices, 16 banks in 4 bank groups.
# JESD212: CK 1.75 GHz (tCK 0.571 ns), WCK at twice CK with data on both
# edges, so 4 transfers per tCK and a BL8 burst takes 2 tCK. Four devices
# make a 128-bit interface.
dram:
  tck_ps: 571
  channels: 4
  ranks: 1
  bank_groups: 4
  banks_per_group: 4
  rows: 16384
  columns: 1024
  bus_bits: 32
  burst_length: 8
  transfers_per_clock: 4
  cl: 20
  cwl: 6
  trcd: 23        # 13 ns
  trp: 23         # 13 ns
  tras: 53        # 30 ns
  trc: 76         # tRAS + tRP
  trrd_s: 10      # 5.5 ns
  trrd_l: 10
  tccd_s: 2
  tccd_l: 3
  tfaw: 41        # 23 ns
  twr: 23         # 13 ns
  twtr_s: 9       # 5 ns
  twtr_l: 11      # 6 ns
  trtp: 4
  trefi: 3327     # 1.9 us
  trfc: 193       # 110 ns
  trtrs: 2
