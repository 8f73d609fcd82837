#!/usr/bin/env bash
# Commit the long runs' current state: pack the LAMMPS restarts a resume reads (compressed, with their
# contact histories; pack_restarts.py), prune earlier clusters' bodies tables, then add and commit
# longruns/ alone (raw restarts, logs and dumps stay out: longruns/.gitignore).
#   bash longruns/save.sh "what changed"
#   bash longruns/save.sh --no-restarts "what changed"   (tables and states only: a machine lost
#       before the next save resumes from bodies tables, contact histories lost)
# Restarts go in at every save since session 20: session 19's machine was shut down mid-session and
# its half hour of lifting since the last --restarts save had to be redone (2.0 MB a save at N = 1400).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--no-restarts" ]; then
  shift
else
  if [ "${1:-}" = "--restarts" ]; then shift; fi   # (the default; the old spelling still works)
  .venv/bin/python longruns/pack_restarts.py pack longruns/*/
fi
.venv/bin/python longruns/keep_latest.py longruns/*/
git add longruns
git commit -qm "longruns: state at $(date -u +%H:%M) UTC${1:+ ($1)}" -- longruns && git log --oneline -1
