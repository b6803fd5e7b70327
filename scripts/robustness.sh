#!/usr/bin/env bash
# Reproduces ROBUSTNESS.md: runs the robustness campaign on TurtleBot3s on
# Bullet (the sweeps in worlds/sweeps/robustness_bullet/) into
# out/robustness/<sweep>/, then writes ROBUSTNESS.md and docs/robustness/*.png
# with render/plots/robustness_report.py. Resumable: run it again after an
# interruption and each sweep continues from its recorded runs. A sweep whose
# file has changed refuses its old folder: remove out/robustness/<sweep>/.
#   scripts/robustness.sh            # FORMATION=path/to/formation to use another build
#   JOBS=N scripts/robustness.sh     # threads per sweep (default: every core)
set -euo pipefail
cd "$(dirname "$0")/.."
formation="${FORMATION:-build/cli/formation}"
out="${OUT:-out/robustness}"
if [[ ! -x "$formation" ]]; then
  echo "robustness.sh: $formation not found; build it first (scripts/build.sh)" >&2
  exit 1
fi
if ! "$formation" check worlds/bullet/robustness_base.yaml >/dev/null; then
  echo "robustness.sh: $formation cannot run engine: bullet; build it with Bullet, or set FORMATION=" >&2
  exit 1
fi
jobs=()
[[ -n "${JOBS:-}" ]] && jobs=(--jobs "$JOBS")
start=$(date +%s)
for sweep in friction noise latency dropout payload disturbance friction_latency; do
  echo "== $sweep" >&2
  "$formation" sweep "worlds/sweeps/robustness_bullet/$sweep.yaml" --out "$out/$sweep" "${jobs[@]}"
done
echo "campaign: $(( $(date +%s) - start )) s wall" >&2
# Debian's interpreter first (python3-matplotlib is installed for it; a python3
# earlier on PATH, a virtualenv or pyenv, may lack matplotlib). PYTHON= overrides.
python="${PYTHON:-$( [[ -x /usr/bin/python3 ]] && echo /usr/bin/python3 || echo python3 )}"
"$python" render/plots/robustness_report.py --runs "$out" --md ROBUSTNESS.md --images docs/robustness
