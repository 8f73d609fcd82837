#!/usr/bin/env bash
# Start every unfinished lift under longruns/ (and every run with a shake_on.json still to shake) in the
# background, one process each (lifts in plain mode, the
# mode they were started in), at low CPU priority; output in longruns/<run>/lift.log.
# A folder holding a file PAUSED (its first line says why) is skipped: delete the file to resume it.
#   bash longruns/resume.sh            (from the repository root, after `make install`)
set -euo pipefail
cd "$(dirname "$0")/.."
py=.venv/bin/python
# restarts committed compressed by the last session (save.sh --restarts): back into place first
$py longruns/pack_restarts.py unpack longruns/*/
for state in longruns/*/lift_t*/lift_state.json; do
  [ -e "$state" ] || continue
  run=$(dirname "$(dirname "$state")"); lift=$(basename "$(dirname "$state")")
  if [ -e "$run/PAUSED" ]; then echo "not resuming $run: $(head -1 "$run/PAUSED")"; continue; fi
  done=$($py -c "import json,sys; print(json.load(open(sys.argv[1]))['done'])" "$state")
  [ "$done" = "True" ] && continue
  t=${lift#lift_t}
  echo "resuming $run at t = $t"
  setsid nohup nice -n 10 .venv/bin/tanglenet dem lift "$run" --time "$t" --plain --no-progress \
    >> "$run/lift.log" 2>&1 < /dev/null &
done
# runs to shake on to later times (a folder with a shake_on.json; longruns/shake_on.py)
for spec in longruns/*/shake_on.json; do
  [ -e "$spec" ] || continue
  run=$(dirname "$spec")
  if [ -e "$run/PAUSED" ]; then echo "not resuming $run: $(head -1 "$run/PAUSED")"; continue; fi
  $py -c "import sys; sys.path.insert(0, 'longruns'); import shake_on; sys.exit(0 if shake_on.has_work(shake_on.Path(sys.argv[1])) else 1)" "$run" || continue
  echo "shaking $run on"
  setsid nohup nice -n 10 $py longruns/shake_on.py "$run" >> "$run/shake.log" 2>&1 < /dev/null &
done
