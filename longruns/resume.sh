#!/usr/bin/env bash
# Start every unfinished lift under longruns/ in the background, one process each (plain mode, the
# mode they were started in), at low CPU priority; output in longruns/<run>/lift.log.
#   bash longruns/resume.sh            (from the repository root, after `make install`)
set -euo pipefail
cd "$(dirname "$0")/.."
py=.venv/bin/python
for state in longruns/*/lift_t*/lift_state.json; do
  [ -e "$state" ] || continue
  run=$(dirname "$(dirname "$state")"); lift=$(basename "$(dirname "$state")")
  done=$($py -c "import json,sys; print(json.load(open(sys.argv[1]))['done'])" "$state")
  [ "$done" = "True" ] && continue
  t=${lift#lift_t}
  echo "resuming $run at t = $t"
  setsid nohup nice -n 10 .venv/bin/tanglenet dem lift "$run" --time "$t" --plain --no-progress \
    >> "$run/lift.log" 2>&1 < /dev/null &
done
