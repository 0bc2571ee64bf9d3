#!/usr/bin/env bash
# Capture OpenGL ES programs with apitrace on Mesa, and record Mesa's own
# renderings of each capture (llvmpipe and softpipe) as reference frames.
#
# Usage:
#   traces/capture.sh                       capture the default set: every
#                                           benchmark of glmark2-es2's default
#                                           suite, and es2gears_x11
#   traces/capture.sh glmark2 'BENCH' ...   capture glmark2-es2 benchmark strings
#   traces/capture.sh program NAME -- CMD…  capture any program (it is stopped
#                                           after --seconds and trimmed to
#                                           --frames frames)
#
# Options (before the mode):
#   --size WxH      window size for glmark2 (default 160x120)
#   --frames N      frames per capture (default 3)
#   --seconds S     run time for programs that do not stop themselves (default 2)
#   --out DIR       output folder (default: traces/glmark2 for glmark2,
#                   traces/programs for programs)
#   --api API       apitrace --api value (default egl)
#   --gltrim A-B    programs: cut frames A to B with gltrim (the trace then
#                   uses a surface it never creates, as trimmed traces do)
#                   instead of keeping frames 0 .. --frames-1 with apitrace trim
#   --manifest FILE the manifest to append to (default traces/manifest.tsv,
#                   which the tests read: give another for captures the
#                   tests should not see, like analysis/speed_accuracy.py's)
#
# For each capture NAME it writes
#   DIR/NAME.trace
#   DIR/NAME/llvmpipe/frame_NNNN.png   one per eglSwapBuffers, rows top to bottom
#   DIR/NAME/softpipe/frame_NNNN.png   (or DIR/NAME/softpipe/UNAVAILABLE,
#                                       saying why softpipe cannot replay it)
# and appends (or replaces) NAME's line in traces/manifest.tsv.
#
# It starts its own Xvfb on a free display and stops it by process id.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
size=160x120
frames=3
seconds=2
out=""
api=egl
manifest_arg=""
gltrim_frames=""

while [ $# -gt 0 ]; do
  case "$1" in
    --size) size=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --api) api=$2; shift 2 ;;
    --manifest) manifest_arg=$2; shift 2 ;;
    --gltrim) gltrim_frames=$2; shift 2 ;;
    -h|--help) sed -n '2,38p' "$0"; exit 0 ;;
    *) break ;;
  esac
done

for tool in apitrace Xvfb; do
  command -v "$tool" >/dev/null || { echo "capture.sh: '$tool' not found; run ./setup.sh first" >&2; exit 1; }
done

# The default suite of glmark2-es2 2023.01: what it runs when given no -b.
default_suite() {
  cat <<'EOF'
build:use-vbo=false
build:use-vbo=true
texture:texture-filter=nearest
texture:texture-filter=linear
texture:texture-filter=mipmap
shading:shading=gouraud
shading:shading=blinn-phong-inf
shading:shading=phong
shading:shading=cel
bump:bump-render=high-poly
bump:bump-render=normals
bump:bump-render=height
effect2d:kernel=0,1,0;1,-4,1;0,1,0;
effect2d:kernel=1,1,1,1,1;1,1,1,1,1;1,1,1,1,1;
pulsar:light=false:quads=5:texture=false
desktop:blur-radius=5:effect=blur:passes=1:separable=true:windows=4
desktop:effect=shadow:windows=4
buffer:columns=200:interleave=false:update-dispersion=0.9:update-fraction=0.5:update-method=map
buffer:columns=200:interleave=false:update-dispersion=0.9:update-fraction=0.5:update-method=subdata
buffer:columns=200:interleave=true:update-dispersion=0.9:update-fraction=0.5:update-method=map
ideas:speed=duration
jellyfish
terrain
shadow
refract
conditionals:fragment-steps=0:vertex-steps=0
conditionals:fragment-steps=5:vertex-steps=0
conditionals:fragment-steps=0:vertex-steps=5
function:fragment-complexity=low:fragment-steps=5
function:fragment-complexity=medium:fragment-steps=5
loop:fragment-loop=false:fragment-steps=5:vertex-steps=5
loop:fragment-steps=5:fragment-uniform=false:vertex-steps=5
loop:fragment-steps=5:fragment-uniform=true:vertex-steps=5
EOF
}

# A file name from a benchmark string: "effect2d:kernel=0,1,0;" -> "effect2d-kernel_0_1_0".
bench_name() {
  echo "$1" | sed -e 's/[:]/-/g' -e 's/=/_/g' -e 's/[^A-Za-z0-9_.-]/_/g' -e 's/__*/_/g' -e 's/_$//' -e 's/_-/-/g'
}

xvfb_pid=""
display=""
start_xvfb() {
  local n
  for n in $(seq 90 200); do
    if [ ! -e "/tmp/.X11-unix/X$n" ] && [ ! -e "/tmp/.X$n-lock" ]; then
      display=":$n"
      break
    fi
  done
  [ -n "$display" ] || { echo "capture.sh: no free X display" >&2; exit 1; }
  # A screen that holds the window (1280x1024, or larger for --size).
  local sw=${size%x*} sh=${size#*x}
  [ "$sw" -ge 1280 ] 2>/dev/null || sw=1280
  [ "$sh" -ge 1024 ] 2>/dev/null || sh=1024
  Xvfb "$display" -screen 0 "${sw}x${sh}x24" -nolisten tcp >/dev/null 2>&1 &
  xvfb_pid=$!
  for _ in $(seq 50); do
    [ -e "/tmp/.X11-unix/X${display#:}" ] && break
    sleep 0.1
  done
  export DISPLAY=$display
}
stop_xvfb() {
  if [ -n "$xvfb_pid" ]; then
    kill "$xvfb_pid" 2>/dev/null || true
    wait "$xvfb_pid" 2>/dev/null || true
  fi
}
trap stop_xvfb EXIT

# Replays TRACE on one Mesa driver and writes DIR/frame_NNNN.png in frame order.
references() {
  local trace=$1 dir=$2 driver=$3
  local tmp
  tmp=$(mktemp -d)
  rm -rf "$dir"
  mkdir -p "$dir"
  GALLIUM_DRIVER=$driver LIBGL_ALWAYS_SOFTWARE=1 \
    apitrace replay --snapshot=frame --snapshot-prefix="$tmp/s_" "$trace" >"$tmp/log" 2>&1 || {
      echo "capture.sh: replay of $trace on $driver failed:" >&2
      tail -5 "$tmp/log" >&2
      rm -rf "$tmp"
      return 1
    }
  local i=0 f
  for f in $(ls "$tmp"/s_*.png | sort); do
    mv "$f" "$(printf '%s/frame_%04d.png' "$dir" "$i")"
    i=$((i + 1))
  done
  rm -rf "$tmp"
  echo "$i"
}

manifest=${manifest_arg:-$here/manifest.tsv}
record() {
  local name=$1 trace=$2 program=$3 args=$4 nframes=$5
  local rel=${trace#"$(cd "$(dirname "$manifest")" && pwd)"/}
  local mesa
  mesa=$(dpkg-query -W -f='${Version}' libgl1-mesa-dri 2>/dev/null || echo unknown)
  [ -f "$manifest" ] || printf 'name\ttrace\tprogram\targs\tframes\tsize\tmesa\tcaptured\n' >"$manifest"
  local tmp
  tmp=$(mktemp)
  awk -F'\t' -v n="$name" 'NR == 1 || $1 != n' "$manifest" >"$tmp"
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$rel" "$program" "$args" "$nframes" "$size" \
    "$mesa" "$(date -u +%Y-%m-%d)" >>"$tmp"
  { head -n 1 "$tmp"; tail -n +2 "$tmp" | sort; } >"$manifest"
  rm -f "$tmp"
}

finish_capture() {
  local name=$1 trace=$2 program=$3 args=$4
  local n_lp n_sp
  n_lp=$(references "$trace" "${trace%.trace}/llvmpipe" llvmpipe) || exit 1
  # softpipe exposes no OpenGL 4.x core context (Mesa 22.3: GL 3.3), so a
  # GL 4 capture cannot replay on it. Then softpipe/UNAVAILABLE says why,
  # and the frames are judged by the 40 dB rule against llvmpipe alone.
  if ! n_sp=$(references "$trace" "${trace%.trace}/softpipe" softpipe 2>"${trace%.trace}.softpipe.log"); then
    if grep -q "waffle_context_create failed\|context" "${trace%.trace}.softpipe.log"; then
      mkdir -p "${trace%.trace}/softpipe"
      { echo "softpipe cannot replay this capture: it could not create the trace's context";
        grep -v '^capture.sh' "${trace%.trace}.softpipe.log"; } >"${trace%.trace}/softpipe/UNAVAILABLE"
      rm -f "${trace%.trace}.softpipe.log"
      echo "capture.sh: $name: softpipe cannot create the context; llvmpipe is the only reference" >&2
      n_sp=$n_lp
    else
      cat "${trace%.trace}.softpipe.log" >&2
      rm -f "${trace%.trace}.softpipe.log"
      exit 1
    fi
  fi
  rm -f "${trace%.trace}.softpipe.log"
  if [ "$n_lp" != "$n_sp" ]; then
    echo "capture.sh: $name: llvmpipe gave $n_lp frames, softpipe $n_sp" >&2
    exit 1
  fi
  record "$name" "$trace" "$program" "$args" "$n_lp"
  echo "captured $name: $n_lp frames, $(stat -c %s "$trace") bytes"
}

capture_glmark2() {
  local bench=$1 dir=$2
  local name trace
  name=$(bench_name "$bench")
  trace=$dir/$name.trace
  mkdir -p "$dir"
  rm -f "$trace"
  LIBGL_ALWAYS_SOFTWARE=1 GALLIUM_DRIVER=llvmpipe \
    apitrace trace --api "$api" -o "$trace" glmark2-es2 -s "$size" -b "$bench:nframes=$frames" \
    >"$dir/.capture.log" 2>&1 </dev/null || {
      echo "capture.sh: glmark2-es2 -b '$bench' failed:" >&2
      tail -5 "$dir/.capture.log" >&2
      exit 1
    }
  rm -f "$dir/.capture.log"
  finish_capture "$name" "$trace" glmark2-es2 "-s $size -b $bench:nframes=$frames"
}

capture_program() {
  local name=$1 dir=$2
  shift 2
  mkdir -p "$dir"
  dir=$(cd "$dir" && pwd)
  local trace=$dir/$name.trace full
  full=$(mktemp --suffix=.trace)
  rm -f "$full" "$trace"
  LIBGL_ALWAYS_SOFTWARE=1 GALLIUM_DRIVER=llvmpipe \
    timeout -s INT "$seconds" apitrace trace --api "$api" -o "$full" "$@" >/dev/null 2>&1 </dev/null || true
  [ -s "$full" ] || { echo "capture.sh: capturing '$*' wrote no trace" >&2; exit 1; }
  if [ -n "$gltrim_frames" ]; then
    gltrim --frames="$gltrim_frames" -o "$trace" "$full" >/dev/null
  else
    apitrace trim --frames="0-$((frames - 1))" -o "$trace" "$full" >/dev/null
  fi
  rm -f "$full"
  # The manifest names a program inside the repository relative to its root.
  local prog=$1 root
  root=$(cd "$here/.." && pwd)
  prog=${prog#"$root"/}
  finish_capture "$name" "$trace" "$prog" "${*:2}"
}

start_xvfb
mode=${1:-default}
[ $# -gt 0 ] && shift
case "$mode" in
  default)
    while read -r bench; do
      capture_glmark2 "$bench" "${out:-$here/glmark2}"
    done < <(default_suite)
    capture_program es2gears "${out:-$here/programs}" es2gears_x11
    ;;
  glmark2)
    [ $# -gt 0 ] || { echo "capture.sh glmark2: give at least one benchmark string" >&2; exit 2; }
    for bench in "$@"; do
      capture_glmark2 "$bench" "${out:-$here/glmark2}"
    done
    ;;
  program)
    [ $# -ge 3 ] && [ "$2" = "--" ] || { echo "usage: capture.sh program NAME -- CMD [ARGS...]" >&2; exit 2; }
    name=$1
    shift 2
    capture_program "$name" "${out:-$here/programs}" "$@"
    ;;
  *)
    echo "capture.sh: unknown mode '$mode' (default, glmark2, program)" >&2
    exit 2
    ;;
esac
