#!/usr/bin/env bash
# Makes the README's pictures from the bundled models (after ./setup.sh build):
#   docs/img/explorer.png  the explorer's screen after the session in tools/readme_demo.txt
#   docs/img/rollouts.png  `export rollouts`: one CEM iteration's samples, elites, plan and elite mean
#   docs/img/compare.png   `export compare`: three planners on the same episode
#   docs/img/episode.gif   `export animation`: the instructed episode, one frame per MPC step
# Usage: tools/readme_pictures.sh [path/to/slgp]
set -euo pipefail
cd "$(dirname "$0")/.."
slgp="${1:-build/app/slgp}"
mkdir -p docs/img
"$slgp" explore --script tools/readme_demo.txt --screenshot docs/img/explorer.png --screenshot-size 120x40
ls -l docs/img
