#!/usr/bin/env bash
# Commit the long runs' current state: prune earlier clusters' bodies tables, then add and commit
# longruns/ alone (restarts, logs and dumps stay out: longruns/.gitignore).
#   bash longruns/save.sh "what changed"
#   bash longruns/save.sh --restarts "what changed"   (before a session ends: also commit, compressed,
#       the LAMMPS restarts a resume reads, with their contact histories; pack_restarts.py)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--restarts" ]; then
  shift
  .venv/bin/python longruns/pack_restarts.py pack longruns/*/
fi
.venv/bin/python longruns/keep_latest.py longruns/*/
git add longruns
git commit -qm "longruns: state at $(date -u +%H:%M) UTC${1:+ ($1)}" -- longruns && git log --oneline -1
