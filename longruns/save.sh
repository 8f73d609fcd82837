#!/usr/bin/env bash
# Commit the long runs' current state: prune earlier clusters' bodies tables, then add and commit
# longruns/ alone (restarts, logs and dumps stay out: longruns/.gitignore).
#   bash longruns/save.sh "what changed"
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/python longruns/keep_latest.py longruns/*/
git add longruns
git commit -qm "longruns: state at $(date -u +%H:%M) UTC${1:+ ($1)}" -- longruns && git log --oneline -1
