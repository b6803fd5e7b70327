#!/usr/bin/env bash
# The main job: install what is missing, build, and run the default formation
# scenario. Outputs land in out/default/: log.csv, summary.json, world.yaml,
# snapshot_final.png, snapshot_chase_final.png, video.mp4 and plots/.
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup.sh
scripts/build.sh
build/cli/formation run worlds/default.yaml --out out/default --render "$@"
