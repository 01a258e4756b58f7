#!/bin/bash
# Make the oracle films (range-b and range-c, 770 and 100 frames), digitise
# each with the black box ejectid and score it. Usage: [SHORT_ONLY=1] make_films.sh [OUT]
set -u
OUT=${1:-/work/films}
F=$(cd "$(dirname "$0")" && pwd)
PY=/usr/bin/python3
EJ=${EJECTID:-$F/../../../build/ejectid}
mkdir -p "$OUT/sim"
$PY "$F/make_traj.py" "$OUT/sim/traj.csv" --t-end 1.6 --ejectid "$EJ"
while read -r name style seed frames; do
  [ -n "${SHORT_ONLY:-}" ] && [ "$frames" = "-" ] && continue
  mkdir -p "$OUT/$name"; cp "$OUT/sim/traj.csv" "$OUT/sim/events.json" "$OUT/$name/"
  extra=(); [ "$frames" != "-" ] && extra=(--frames "$frames")
  nice -n 10 $PY "$F/render_film.py" "$OUT/$name/traj.csv" "$OUT/$name/case" --style "$style" --seed "$seed" "${extra[@]}" --force
  "$EJ" digitise "$OUT/$name/case" --out "$OUT/$name/dig" --force > "$OUT/$name/dig.log" 2>&1
  echo "== $name: digitise exit $?"; cat "$OUT/$name/dig.log"
  [ -s "$OUT/$name/dig/digitised.csv" ] && $PY "$F/score_digitised.py" "$OUT/$name/truth" "$OUT/$name/dig/digitised.csv" --aims range-b --json "$OUT/$name/score.json"
done <<LIST
range-b-short range-b 12 100
range-b range-b 11 -
range-c-short range-c 14 100
range-c range-c 13 -
LIST
