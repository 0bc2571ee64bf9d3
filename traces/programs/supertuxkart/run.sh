#!/usr/bin/env bash
# SuperTuxKart 1.4 (Debian `supertuxkart`, not installed by setup.sh: its
# data package is 700 MB) racing one lap on its own, for traces/capture.sh:
#
#   traces/capture.sh --api gl --size 320x240 --seconds 300 --frames 32 \
#       --out traces/programs program stk-TRACK -- \
#       traces/programs/supertuxkart/run.sh TRACK [SECONDS]
#
# (committed: lighthouse and mines. 32 frames: about 25 of loading, then the
# race's first frames. Tracks whose sky is a cube map, uploaded with the
# generic GL_COMPRESSED_RGBA that Mesa compresses to DXT5 with its own
# encoder, land below 40 dB from llvmpipe: see README.md. A cut of
# race frames alone with --gltrim replays wrongly even on llvmpipe: the
# game's persistent buffers and state set while loading are not in it.)
# Install it with `apt-get install supertuxkart`. The game runs with a home
# of its own ($STK_HOME, default /tmp/gpusim-stk-home) holding the committed
# config.xml next to this script, whose settings are why a race frame is
# practical on llvmpipe:
#   - enable_dynamic_lights="false": the forward renderer. The deferred one
#     draws a G-buffer and light volumes (and image-based lighting) a frame.
#   - Degraded_IBL="true" and --disable-ibl: no image-based lighting. With
#     it, the first race frame of a track with a sky box spent over ten
#     minutes in one llvmpipe thread.
#   - shadows_resolution="0", ssao, mlaa, glow, bloom, light shafts, light
#     scattering and motion blur off, particles off: each is a full-screen
#     pass or more.
#   - enable_texture_compression="true": textures are S3TC (DXT5), as the
#     game ships them to a GPU; christmas-mode and easter-ear-mode "2" keep
#     the karts the same whatever the date.
#   - max_texture_size="128": textures at most 128 texels on a side (the
#     game's own option), so that the capture stays near 12 MB.
#   - 320x240 windowed.
# STK compresses a texture the first time it loads it (glTexImage2D into a
# compressed format, which the simulator does not do) and caches the
# blocks; later runs upload the cached blocks with glCompressedTexImage2D.
# So the first run for a track fills the cache untraced (LD_PRELOAD removed).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
track=${1:?usage: run.sh TRACK [SECONDS]}
seconds=${2:-20}
stk=${STK:-/usr/games/supertuxkart}
[ -x "$stk" ] || { echo "run.sh: $stk not found: apt-get install supertuxkart" >&2; exit 1; }
home=${STK_HOME:-/tmp/gpusim-stk-home}
mkdir -p "$home/.config/supertuxkart/config-0.10"
cp "$here/config.xml" "$home/.config/supertuxkart/config-0.10/config.xml"
# KARTS (default 1): more karts, more draws a frame (8: about 200).
args=(-R "--track=$track" "--numkarts=${KARTS:-1}" --laps=1 "--profile-time=$seconds" -s 320x240 -w
      --disable-dynamic-lights --disable-ibl --shadows=0 --disable-particles
      --enable-texture-compression --anisotropic=0 --disable-light-shaft --disable-glow
      --disable-bloom --disable-ssao --disable-mlaa --disable-motion-blur)
marker="$home/.cache/supertuxkart/gpusim-warm-$track"
if [ ! -e "$marker" ]; then
  env -u LD_PRELOAD HOME="$home" "$stk" "${args[@]}" "--profile-time=2" >/dev/null 2>&1 </dev/null
  touch "$marker"
  cp "$here/config.xml" "$home/.config/supertuxkart/config-0.10/config.xml"
fi
exec env HOME="$home" "$stk" "${args[@]}"
