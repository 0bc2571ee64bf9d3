#!/usr/bin/env bash
# The speed benchmark: runs traces through gpusim at each fidelity level
# (default config unless --config/--set say otherwise) and, in the same run,
# replays each trace once with apitrace on Mesa llvmpipe with one thread
# (LP_NUM_THREADS=1) under an Xvfb of its own. Prints per trace and level:
# host seconds per frame, simulated core cycles per host second, shaded
# fragments per host second, peak RSS, the llvmpipe replay's wall time and
# the ratio of the two; then per level the totals and the geometric-mean
# ratio to llvmpipe.
#
#   analysis/bench.sh                          # traces/manifest.tsv and traces/hd (1920x1080)
#   analysis/bench.sh --hd                     # the 1920x1080 captures only
#   analysis/bench.sh --levels approximate traces/glmark2/terrain.trace
#   analysis/bench.sh --threads 1 ...          # gpusim run --threads (default: the host's cores)
#   analysis/bench.sh --no-mesa ...            # gpusim only
#
# Results also go to bench-out/bench.tsv. It is a benchmark, not a test:
# nothing here passes or fails.
set -euo pipefail
cd "$(dirname "$0")/.."
GPUSIM=${GPUSIM:-./build/gpusim}
OUT=${OUT:-bench-out}
args=()
traces=()
manifests=(traces/manifest.tsv traces/hd/manifest.tsv)
levels=functional,approximate,detailed
mesa=1
while [ $# -gt 0 ]; do
  case "$1" in
    --config|-c|--set|--threads) args+=("$1" "$2"); shift 2 ;;
    --levels) levels=$2; shift 2 ;;
    --hd) manifests=(traces/hd/manifest.tsv); shift ;;
    --no-mesa) mesa=0; shift ;;
    -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
    *) traces+=("$1"); shift ;;
  esac
done
if [ ${#traces[@]} -eq 0 ]; then
  for m in "${manifests[@]}"; do
    [ -f "$m" ] || continue
    while IFS=$'\t' read -r name trace rest; do
      [ "$name" = name ] && continue
      # The committed manifest's paths are under traces/; capture.sh
      # --manifest writes them from the repository's root.
      if [ -f "$trace" ]; then traces+=("$trace"); else traces+=("traces/$trace"); fi
    done < "$m"
  done
fi
[ -x "$GPUSIM" ] || { echo "bench.sh: $GPUSIM not built (run ./setup.sh)" >&2; exit 1; }
mkdir -p "$OUT"

xpid=""
cleanup() { [ -n "$xpid" ] && kill "$xpid" 2>/dev/null || true; }
trap cleanup EXIT
if [ $mesa = 1 ]; then
  command -v apitrace >/dev/null && command -v Xvfb >/dev/null || { echo "bench.sh: apitrace and Xvfb are needed (or --no-mesa)" >&2; exit 1; }
  display=:$((90 + RANDOM % 400))
  Xvfb "$display" -screen 0 1920x1080x24 -nolisten tcp >/dev/null 2>&1 &
  xpid=$!
  sleep 2
fi

tsv="$OUT/bench.tsv"
printf 'trace\tlevel\tframes\thost_s\ts_per_frame\tcycles_per_s\tfragments_per_s\tpeak_rss_mib\tmesa_s\tratio\n' > "$tsv"
for t in "${traces[@]}"; do
  name=$(basename "$t" .trace)
  mesa_s=-
  if [ $mesa = 1 ]; then
    /usr/bin/time -f '%e' -o "$OUT/mtime.txt" env DISPLAY="$display" LP_NUM_THREADS=1 GALLIUM_DRIVER=llvmpipe \
      apitrace replay "$t" > /dev/null 2>&1 || true
    mesa_s=$(tail -1 "$OUT/mtime.txt")
  fi
  for level in ${levels//,/ }; do
    dir="$OUT/$name-$level"
    rm -rf "$dir"
    /usr/bin/time -f '%e %M' -o "$OUT/time.txt" "$GPUSIM" run "$t" -o "$dir" -q --fidelity "$level" "${args[@]}" > /dev/null 2> "$OUT/err.txt" ||
      { echo "bench.sh: gpusim failed on $t at $level:" >&2; cat "$OUT/err.txt" >&2; exit 1; }
    read -r wall rss < "$OUT/time.txt"
    /usr/bin/python3 - "$dir/host.json" "$wall" "$rss" "$mesa_s" "$name" "$level" >> "$tsv" <<'PY'
import json, sys
h = json.load(open(sys.argv[1]))
wall, rss, mesa, name, level = float(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6]
frames = max(1, h["frames"])
cps = h.get("simulated_cycles_per_second", 0.0)
ratio = f"{wall / float(mesa):.2f}" if mesa not in ("-", "") and float(mesa) > 0 else "-"
print(f"{name}\t{level}\t{h['frames']}\t{wall:.2f}\t{wall / frames:.3f}\t{cps:.0f}\t{h['fragments_shaded'] / wall:.0f}\t{rss / 1024:.1f}\t{mesa}\t{ratio}")
PY
  done
done

/usr/bin/python3 - "$tsv" <<'PY'
import math, sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])][1:]
print(f"{'trace':<40} {'level':<12} {'frames':>6} {'host s':>7} {'s/frame':>8} {'Mcycles/s':>10} {'Mfrag/s':>8} {'RSS MiB':>8} {'mesa s':>7} {'ratio':>6}")
for r in rows:
    print(f"{r[0][:40]:<40} {r[1]:<12} {r[2]:>6} {r[3]:>7} {r[4]:>8} {float(r[5]) / 1e6:>10.2f} {float(r[6]) / 1e6:>8.3f} {r[7]:>8} {r[8]:>7} {r[9]:>6}")
for level in dict.fromkeys(r[1] for r in rows):
    rs = [r for r in rows if r[1] == level]
    host = sum(float(r[3]) for r in rs)
    frames = sum(int(r[2]) for r in rs)
    ratios = [float(r[9]) for r in rs if r[9] != "-"]
    peak = max(float(r[7]) for r in rs)
    print(f"{level}: {len(rs)} traces, {frames} frames, {host:.1f} host s, {host / max(1, frames):.3f} s/frame, peak RSS {peak:.0f} MiB", end="")
    if ratios:
        mesa = sum(float(r[8]) for r in rs if r[8] != "-")
        print(f"; llvmpipe {mesa:.1f} s; geometric-mean ratio {math.exp(sum(map(math.log, ratios)) / len(ratios)):.2f}x")
    else:
        print()
PY
