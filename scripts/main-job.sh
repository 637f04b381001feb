#!/usr/bin/env bash
# The main job on built-in defaults: the experiment of
# protocols/roughness-2afc.toml (2.5D at several s against conventional
# shading, several light angles, a cylinder with the built-in plaster
# texture), then its analysis.
#
#   scripts/main-job.sh            a person at a display answers; without a
#                                  display, a simulated observer does, under
#                                  a virtual X server (xvfb-run)
#   scripts/main-job.sh --simulate always the simulated observer
#
# Files: data/ (the trial logs, relief run's format) and results/ (relief
# analyse: fits.tsv, plots, report.html), in the current folder.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
relief="$root/build/release/relief"
protocol="$root/protocols/roughness-2afc.toml"
# Thresholds that follow the tan-power law (docs/ANALYSIS.md), as the
# analysis tests; the analysis fits the same family, with the default prior
# (bounded estimates and posterior intervals even where 10 trials a level
# say little).
family=weibull
model="psychometric:family=$family,kappa=0.05,k=1,beta=3,lapse=0.02,seed=7,realtime=false"

simulate=0
case "${1:-}" in
  "") ;;
  --simulate) simulate=1 ;;
  *) echo "main-job.sh: unknown argument '$1' (only --simulate)" >&2; exit 2 ;;
esac
if [ ! -x "$relief" ]; then
  echo "main-job.sh: $relief is not built: run scripts/build.sh" >&2
  exit 2
fi

if [ "$simulate" = 0 ] && [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  echo "== relief run: the experiment, full screen (Esc pauses, Q saves and quits)"
  "$relief" run "$protocol" --observer p01
else
  echo "== relief run: the experiment, answered by a simulated observer" \
    "under a virtual display"
  xvfb-run -a -s "-screen 0 1920x1080x24" \
    "$relief" run "$protocol" --observer sim01 --simulate "$model"
fi
echo "== relief analyse: psychometric fits across s and light angle"
"$relief" analyse data --out results --family "$family" --prior default
echo "== done: trial logs in data/, fits, plots and report.html in results/"
