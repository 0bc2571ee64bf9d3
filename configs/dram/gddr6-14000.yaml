# GDDR6 at 14 Gb/s per pin, 16 Gb devices with two x16 channels each, 16
# banks in 4 bank groups, BL16. JESD250: CK 1.75 GHz (tCK 0.571 ns) and 8
# transfers per tCK, so a burst takes 2 tCK. Four devices make eight
# channels, a 128-bit interface.
dram:
  tck_ps: 571
  channels: 8
  ranks: 1
  bank_groups: 4
  banks_per_group: 4
  rows: 16384
  columns: 2048
  bus_bits: 16
  burst_length: 16
  transfers_per_clock: 8
  cl: 24          # 13.7 ns
  cwl: 6
  trcd: 26        # 14.8 ns
  trp: 26         # 14.8 ns
  tras: 53        # 30 ns
  trc: 79         # tRAS + tRP
  trrd_s: 5
  trrd_l: 6
  tccd_s: 2
  tccd_l: 3
  tfaw: 28        # 16 ns
  twr: 26         # 14.8 ns
  twtr_s: 9       # 5 ns
  twtr_l: 11      # 6 ns
  trtp: 4
  trefi: 3333     # 1.9 us
  trfc: 210       # 120 ns
  trtrs: 2
