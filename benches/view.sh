#!/usr/bin/env bash
# The live window's speed (docs/src/benchmarks.md, "The live window"): `jetflex view` under an Xvfb this starts (a free
# display number, stopped by its PID), each scene for 10 simulated seconds in real time; prints
# the real-time factor while running, the frames drawn per second and where a frame's time went,
# as `view` reports them; then, in the same sitting, the off-screen renderer's frame rate on the
# same frames at the same size and settings (examples/render_fps.rs: render only, the physics
# stepped beforehand), and again with the same physics stepped in real time beside it (as the
# window's simulation thread does), and the ratios: window / off-screen, window / off-screen
# capped at the window's 60 Hz publication rate (a window shows no more frames than the
# simulation publishes), window / off-screen beside the physics.
#
#   benches/view.sh [SECONDS]     (needs xvfb: scripts/setup; builds the release binary)
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-10}"
cargo build --release --bin jetflex --example render_fps
target="$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')/release"
bin="$target/jetflex"
offscreen="$target/examples/render_fps"
exec 3< <(exec Xvfb -displayfd 1 -screen 0 1600x1200x24 -nolisten tcp 2>/dev/null)
read -r n <&3
# The process substitution's PID: this Xvfb, never another one on the machine.
xvfb=$!
trap 'kill "$xvfb" 2>/dev/null || true' EXIT
tmp="$(mktemp -d)"
cd "$tmp"
# model_d at 800x600 without multisampling or shadows: drawn under the 60 Hz publication rate
# and with next to no physics (planar, 0.3 ms a frame), so its ratio is the window's own cost.
for args in "scenes/model_d.toml" \
            "scenes/model_d.toml --size 800x600 --set render.msaa=1 --set render.shadows=false" \
            "scenes/quadruped.toml --size 640x480" \
            "scenes/quadruped.toml --size 640x480 --set render.msaa=1 --set render.shadows=false"; do
  set -- $args
  scene="$OLDPWD/$1"; shift
  window="$(DISPLAY=":$n" "$bin" view "$scene" --until "$secs" "$@" | sed "s|$OLDPWD/||")"
  echo "$window"
  off="$("$offscreen" "$scene" "$secs" "$@" | sed "s|$OLDPWD/||")"
  echo "$off"
  beside="$("$offscreen" "$scene" "$secs" "$@" --beside-physics | sed "s|$OLDPWD/||")"
  echo "$beside"
  python3 - "$window" "$off" "$beside" <<'PY'
import re, sys
w = float(re.search(r"\(([0-9.]+) fps\)", sys.argv[1]).group(1))
o = float(re.search(r": ([0-9.]+) fps", sys.argv[2]).group(1))
b = float(re.search(r": ([0-9.]+) fps", sys.argv[3]).group(1))
print(f"  window {w:.1f} fps / off-screen {o:.1f} fps = {w / o:.2f}; / min(off-screen, 60) = {w / min(o, 60.0):.2f}; / off-screen beside the physics {b:.1f} fps = {w / b:.2f}")
PY
done
