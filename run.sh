#!/usr/bin/env bash
# The main job: install what is missing, build, and run the default formation
# scenario, three TurtleBot3 burgers on the Bullet engine (worlds/default.yaml).
# Outputs land in out/default/: log.csv, log.schema.json, summary.json,
# world.yaml, snapshot_final.png, snapshot_chase_final.png, video.mp4 and plots/.
#   ./run.sh                                        # the default, on Bullet
#   WORLD=worlds/default_kinematic.yaml ./run.sh    # its kinematic twin (or any world)
#   ./run.sh --seed 3                               # more options for `formation run`
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup.sh
scripts/build.sh
build/cli/formation run "${WORLD:-worlds/default.yaml}" --out "${OUT:-out/default}" --render "$@"
