#!/usr/bin/env bash
# The x264 settings of the run videos, chosen by measurement: the default
# kinematic run's video frames are captured raw once (1280 x 720 RGB, through
# `formation render --ffmpeg` pointing at a wrapper that keeps a copy of what
# it is fed), then encoded at each preset and CRF as `formation render` would
# (libx264, yuv420p), on one core (taskset), and compared with the raw frames
# (SSIM, ffmpeg's ssim filter; 1 is identical). Prints one row per setting:
# encoder processor time per frame, file size, SSIM.
#   bench/video_settings.sh [FORMATION]      # default build/cli/formation
# Environment: PRESETS, CRFS (space-separated), CORE (default 0), OUT (a work
# folder, default a temporary one, removed at the end).
set -euo pipefail
cd "$(dirname "$0")/.."
formation="${1:-build/cli/formation}"
presets="${PRESETS:-ultrafast superfast veryfast faster medium}"
crfs="${CRFS:-20 23 26}"
core="${CORE:-0}"
work="${OUT:-$(mktemp -d)}"
keep="${OUT:+1}"
mkdir -p "$work"
cleanup() { [[ -n "$keep" ]] || rm -rf "$work"; }
trap cleanup EXIT

"$formation" run worlds/default_kinematic.yaml --out "$work/run" --quiet
cat > "$work/tee_ffmpeg.sh" <<EOF
#!/bin/sh
tee "$work/frames.rgb" | exec ffmpeg "\$@"
EOF
chmod +x "$work/tee_ffmpeg.sh"
"$formation" render "$work/run" --quiet --no-plots --ffmpeg "$work/tee_ffmpeg.sh" >/dev/null
size=1280x720
frames=$(( $(stat -c %s "$work/frames.rgb") / (1280 * 720 * 3) ))
echo "frames: $frames raw at $size ($(date -u +%F), $(git rev-parse --short HEAD), core $core)"
printf '%-10s %4s %14s %10s %8s\n' preset crf "cpu ms/frame" "size kB" SSIM
for preset in $presets; do
  for crf in $crfs; do
    out="$work/$preset-$crf.mp4"
    cpu=$( { /usr/bin/time -f '%U %S' taskset -c "$core" ffmpeg -hide_banner -loglevel error -y \
              -f rawvideo -pix_fmt rgb24 -s $size -r 30 -i "$work/frames.rgb" \
              -c:v libx264 -preset "$preset" -crf "$crf" -pix_fmt yuv420p -f mp4 "$out"; } 2>&1 | tail -1 )
    ms=$(awk -v c="$cpu" -v n="$frames" 'BEGIN { split(c, a, " "); printf "%.2f", 1000 * (a[1] + a[2]) / n }')
    ssim=$(ffmpeg -hide_banner -nostats -i "$out" -f rawvideo -pix_fmt rgb24 -s $size -r 30 -i "$work/frames.rgb" \
             -lavfi "[0:v]format=rgb24[a];[a][1:v]ssim" -f null - 2>&1 | sed -n 's/.*All:\([0-9.]*\).*/\1/p')
    printf '%-10s %4s %14s %10s %8s\n' "$preset" "$crf" "$ms" "$(( $(stat -c %s "$out") / 1024 ))" "$ssim"
  done
done
