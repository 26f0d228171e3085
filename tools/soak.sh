#!/usr/bin/env bash
# Soak test (not part of the test command): long runs of the two frame loops with the Vulkan validation layer
# on, watching resident memory. Needs the Release build (build/release/player/densehead) and a model.
#
# Usage: tools/soak.sh [MODEL.glb] [FRAMES] [PLAYER-SECONDS]    (default: out/demo/model.glb, 20000, 600)
#   (a) `densehead render --validate` of FRAMES frames headless (64×64 PNG with 4× MSAA: every frame blends,
#       recomputes normals, renders and reads back on the GPU, the cheapest output that does);
#   (b) `densehead play --validate --script` in a private Xvfb for about PLAYER-SECONDS: a track looping with
#       mode, viseme, camera and speed changes between `report` lines, then `quit`.
# Each run's VmRSS (/proc/PID/status) is sampled every 2 s; the report compares RSS after warm-up (10 % of
# the frames / the script's first block, where every command runs once) with RSS at the end (target: < 1 %
# growth) and counts validation messages (target: none; objects still alive at vkDestroyDevice are
# reported by the layer's object tracking as validation errors, so "leaked at exit" is the count of those).
# Logs and samples: build/soak/. Exit status 1 when a target is missed. SOAK_PARTS="render" or "play" runs
# one of the two (default: both).
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/env.sh
model=${1:-out/demo/model.glb}
frames=${2:-20000}
player_seconds=${3:-600}
densehead=${DENSEHEAD:-$PWD/build/release/player/densehead}  # DENSEHEAD=… for another build
work=$PWD/build/soak
[ -x "$densehead" ] || { echo "soak: build first: cmake --build build/release" >&2; exit 1; }
[ -f "$model" ] || { echo "soak: no model $model (bash tools/demo.sh writes out/demo/model.glb)" >&2; exit 1; }
ls /usr/share/vulkan/explicit_layer.d/ 2>/dev/null | grep -qi validation ||
  { echo "soak: VK_LAYER_KHRONOS_validation is not installed (Debian: vulkan-validationlayers)" >&2; exit 1; }
rm -rf "$work" && mkdir -p "$work"
model=$(realpath "$model")
modes=$(grep -ao '"targetNames":\[[^]]*\]' "$model" | head -1 | grep -o '"[^"]*"' | tail -n +2 | wc -l)

# make_track ROWS: a track at 120 rows per second, each mode a sine of its own period (amplitude 20).
make_track() {
  printf 'time'; for ((k = 1; k <= modes; ++k)); do printf ',mode%d' "$k"; done; echo
  awk -v n="$1" -v q="$modes" 'BEGIN { for (i = 0; i < n; ++i) { t = i / 120; printf "%.6f", t;
    for (k = 1; k <= q; ++k) printf ",%.4f", 20 * sin(6.2831853 * t * k / 3.0); printf "\n" } }'
}
make_track 1200 >"$work/track.csv"  # the player's: 10 s

# sample_rss PID LOG: "seconds-since-start rss-kB" every 2 s while PID lives.
sample_rss() {
  local pid=$1 log=$2 start
  start=$(date +%s)
  while kill -0 "$pid" 2>/dev/null; do
    rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || true)
    [ -n "$rss" ] && echo "$(($(date +%s) - start)) $rss" >>"$log"
    sleep 2
  done
}

# growth LOG WARMUP-SECONDS: RSS at the first sample at or after the warm-up; RSS at the end, the largest
# sample of the last 10 % of the run (the very last samples fall in the tear-down, when memory is given back);
# the peak; growth from warm-up to end in %.
growth() {
  awk -v w="$2" '{ t[NR] = $1; r[NR] = $2; if ($1 >= w && !warm) warm = $2; if ($2 > max) max = $2 }
    END { if (!warm) warm = r[NR]; for (i = 1; i <= NR; ++i) if (t[i] >= 0.9 * t[NR] && r[i] > end) end = r[i];
          printf "%d %d %d %.2f\n", warm, end, max, 100 * (end - warm) / warm }' "$1"
}

# run_sampled NAME COMMAND…: runs it with stdout + stderr to $work/NAME.log and its RSS sampled to
# $work/NAME_rss.txt; sets `code` (its exit status) and `elapsed` (s).
run_sampled() {
  local name=$1 start pid sampler
  shift
  start=$(date +%s)
  "$@" >"$work/$name.log" 2>&1 &
  pid=$!
  sample_rss "$pid" "$work/${name}_rss.txt" &
  sampler=$!
  set +e; wait "$pid"; code=$?; set -e
  wait "$sampler" || true
  elapsed=$(($(date +%s) - start))
}

status=0
report() {  # NAME LOG OUTPUT WARMUP EXIT
  local name=$1 samples=$2 output=$3 warmup=$4 exit_code=$5
  read -r warm last max pct <<<"$(growth "$samples" "$warmup")"
  local messages leaked
  messages=$(grep -c 'validation \(error\|warning\)' "$output" || true)
  leaked=$(grep -c 'has not been destroyed\|not destroyed\|was not destroyed' "$output" || true)
  printf '%s: exit %d; RSS after warm-up %d kB, at the end %d kB (growth %s %%, peak %d kB); validation messages %d; objects leaked at exit %d\n' \
    "$name" "$exit_code" "$warm" "$last" "$pct" "$max" "$messages" "$leaked" | tee -a "$work/summary.txt"
  if [ "$exit_code" -ne 0 ] || [ "$messages" -ne 0 ] || [ "$leaked" -ne 0 ] ||
    awk -v p="$pct" 'BEGIN { exit !(p >= 1.0) }'; then status=1; fi
}

parts=${SOAK_PARTS:-render play}
if [[ " $parts " == *" render "* ]]; then
echo "== (a) render: $frames frames headless, validation on"
make_track "$frames" >"$work/render_track.csv"  # one frame per row
run_sampled render "$densehead" render --validate --model "$model" --track "$work/render_track.csv" \
  --width 64 --height 64 --format png --out "$work/frames"
echo "render: $frames frames in $elapsed s; $(ls "$work/frames" 2>/dev/null | wc -l) frames written" | tee -a "$work/summary.txt"
# Warm-up: the first 10 % of the frames (by the progress lines' rate).
warmup=$(awk -v e="$elapsed" 'BEGIN { printf "%d", e / 10 }')
report render "$work/render_rss.txt" "$work/render.log" "$warmup" "$code"
rm -rf "$work/frames"
fi

[[ " $parts " == *" play "* ]] || exit $status
echo "== (b) play: ~$player_seconds s in Xvfb, validation on"
# A free display number for a private Xvfb.
display=90
while [ -e "/tmp/.X11-unix/X$display" ] || [ -e "/tmp/.X$display-lock" ]; do display=$((display + 1)); done
Xvfb ":$display" -screen 0 1280x800x24 -nolisten tcp -noreset >"$work/xvfb.log" 2>&1 &
xvfb=$!
trap 'kill "$xvfb" 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -e "/tmp/.X11-unix/X$display" ] && break; sleep 0.1; done
block() {  # one pass of changes, ~$1 frames
  local w=$(($1 / 8))
  printf 'play\nloop 0 4\nwait %d\nreport\nspeed 0.5\nset mode1 2\nwait %d\nspeed 1\ncamera mouth\nwait %d\n' "$w" "$w" "$w"
  printf 'viseme m\nwait %d\nreset\nplay\ncamera three-quarter\nwait %d\norbit 20 5 1.2\nseek 1.5\nwait %d\n' "$w" "$w" "$w"
  printf 'loop off\ncamera front\nwait %d\nspeed 2\nwait %d\nreport\n' "$w" "$w"
}
# Calibration: frames per second of this machine now.
{ block 80; echo quit; } >"$work/calibrate.txt"
t0=$(date +%s.%N)
DISPLAY=":$display" "$densehead" play --validate -q --model "$model" --track "$work/track.csv" --width 800 \
  --height 600 --vsync off --script "$work/calibrate.txt" >"$work/calibrate.log" 2>&1
rate=$(awk -v t0="$t0" -v t1="$(date +%s.%N)" 'BEGIN { printf "%.2f", 80 / (t1 - t0) }')
total=$(awk -v r="$rate" -v s="$player_seconds" 'BEGIN { printf "%d", r * s }')
blocks=$((total / 400 + 1))
echo "play: ~$rate frames/s (calibration, start-up included): $blocks blocks of 400 frames"
{ for ((b = 0; b < blocks; ++b)); do block 400; done; echo quit; } >"$work/script.txt"
export DISPLAY=":$display"
run_sampled play "$densehead" play --validate --model "$model" --track "$work/track.csv" --width 800 \
  --height 600 --vsync off --script "$work/script.txt"
echo "play: $(grep -c '^report' "$work/play.log" || true) report lines, $elapsed s; last: $(grep '^report' "$work/play.log" | tail -1)" |
  tee -a "$work/summary.txt"
# Warm-up: the first block (every command of the script done once), up to its second report line.
warmup=$(grep '^report' "$work/play.log" | sed -n 2p | sed -E 's/.* wall=([0-9]+).*/\1/')
report play "$work/play_rss.txt" "$work/play.log" "${warmup:-60}" "$code"
exit $status
