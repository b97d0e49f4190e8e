#!/usr/bin/env bash
# Crash safety: every command that writes files is killed with SIGKILL at several moments of
# its run; each output it names must then be either the previous file (seeded as "OLD") or a
# complete new one (PNG with its IEND trailer, JSON ending in "}", CSV whose last row has the
# header's columns, HTML ending in "</html>", YAML ending in a newline), never a torn file.
#   sigkill_outputs.sh SMC SOURCE_DIR WORK_DIR
set -euo pipefail
smc="$(realpath "$1")"; src="$(realpath "$2")"; work="$3"
[ -x "$smc" ] || { echo "FAIL: $1 is not an executable"; exit 1; }
rm -rf "$work"; mkdir -p "$work/tmp"
cd "$work"
# The killed runs' scratch directories go here, not into the machine's /tmp (checked at the end).
export TMPDIR="$work/tmp"
xl="$src/datasets/xl330-pendulum/processed"
checked=0; failed=0; old=0; new=0; absent=0

complete() {  # complete FILE: a whole file of its kind
  local f="$1"
  case "$f" in
    *.png) [ "$(tail -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = "49454e44ae426082" ] ;;
    *.json) [ "$(tail -c 2 "$f" | od -An -c | tr -d ' ')" = '}\n' ] ;;
    *.html) tail -c 8 "$f" | grep -q '</html>' ;;
    *.csv)
      [ "$(tail -c 1 "$f" | od -An -tx1 | tr -d ' ')" = "0a" ] || return 1
      local header last
      header=$(grep -v '^#' "$f" | head -1 | tr -cd ',' | wc -c)
      last=$(tail -1 "$f" | tr -cd ',' | wc -c)
      [ "$header" = "$last" ] ;;
    *) [ "$(tail -c 1 "$f" | od -An -tx1 | tr -d ' ')" = "0a" ] ;;
  esac
}

# check NAME DELAY FILE...: each file is OLD, or complete; a missing file passes only if it
# was not seeded (a directory the command had not written yet).
check() {
  local name="$1" delay="$2"; shift 2
  for f in "$@"; do
    checked=$((checked + 1))
    if [ ! -e "$f" ]; then
      if [ -e "$f.seeded" ]; then echo "FAIL $name (kill at ${delay} s): $f vanished"; failed=$((failed + 1)); fi
      absent=$((absent + 1))
      continue
    fi
    if [ "$(head -c 4 "$f")" = "OLD" ] && [ "$(wc -c < "$f")" -le 4 ]; then
      old=$((old + 1))
      continue
    fi
    new=$((new + 1))
    if ! complete "$f"; then
      echo "FAIL $name (kill at ${delay} s): $f is torn ($(wc -c < "$f") bytes)"
      failed=$((failed + 1))
    fi
  done
}

seed() { for f in "$@"; do mkdir -p "$(dirname "$f")"; echo OLD > "$f"; touch "$f.seeded"; done; }
unseed() { for f in "$@"; do rm -f "$f.seeded"; done; }

# kill_at NAME DELAY OUTPUTS -- COMMAND...: seeds the outputs, runs the command, kills it
# after DELAY seconds (counts whether the kill found it still running).
kill_at() {
  local name="$1" delay="$2"; shift 2
  local outs=()
  while [ "$1" != "--" ]; do outs+=("$1"); shift; done
  shift
  seed "${outs[@]}"
  "$@" > /dev/null 2>&1 &
  local pid=$!
  sleep "$delay"
  kills=$((kills + 1))
  if kill -9 "$pid" 2>/dev/null; then running=$((running + 1)); fi
  wait "$pid" 2>/dev/null || true
  check "$name" "$delay" "${outs[@]}"
  # whatever a later (or earlier) file of the command's kind it wrote must be whole too
  unseed "${outs[@]}"
}

# kill_series NAME FRESH OUTPUTS -- COMMAND...: the kill moments come from the command's own
# run on this build (a sanitizer build is 2-20 times slower than Release): one whole run
# measures when its first output appears (T1) and when it exits (T); the kills then fall
# before any output (0.3 T1, 0.8 T1), while the outputs are being written (halfway between T1
# and T) and around the end (0.97 T, 1.2 T). FRESH (a directory, or -) is emptied before every
# run, for a command that would otherwise resume from what the last one left.
kill_series() {
  local name="$1" fresh="$2"; shift 2
  local outs=() args=("$@")
  while [ "$1" != "--" ]; do outs+=("$1"); shift; done
  shift
  [ "$fresh" = - ] || rm -rf "$fresh"
  rm -f "${outs[@]}"
  local t0 t1="" t pid
  t0=$EPOCHREALTIME
  "$@" > /dev/null 2>&1 &
  pid=$!
  while kill -0 "$pid" 2>/dev/null; do
    if [ -z "$t1" ]; then
      for f in "${outs[@]}"; do [ -e "$f" ] && { t1=$EPOCHREALTIME; break; }; done
    fi
    sleep 0.005
  done
  wait "$pid" || { echo "FAIL $name: the uninterrupted run failed"; failed=$((failed + 1)); return; }
  t=$EPOCHREALTIME
  [ -n "$t1" ] || t1=$t
  local times
  times=$(awk -v a="$t0" -v b="$t1" -v c="$t" 'BEGIN {
    t1 = b - a; T = c - a;
    printf "%.3f %.3f %.3f %.3f %.3f", 0.3 * t1, 0.8 * t1, t1 + 0.5 * (T - t1), 0.97 * T, 1.2 * T }')
  echo "$name: first output at $(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.2f", b - a}') s," \
    "exit at $(awk -v a="$t0" -v c="$t" 'BEGIN{printf "%.2f", c - a}') s; kills at $times s"
  local i=0 before
  for d in $times; do
    [ "$fresh" = - ] || rm -rf "$fresh"
    before=$running
    kill_at "$name" "$d" "${args[@]}"
    i=$((i + 1))
    # the first two fall well before the first output: the command must still be running
    if [ "$i" -le 2 ]; then
      early_kills=$((early_kills + 1))
      [ "$running" -gt "$before" ] && early_running=$((early_running + 1))
    fi
  done
}

kills=0; running=0; early_kills=0; early_running=0
kill_series simulate - sim/open.csv sim/open.json -- \
  "$smc" simulate --robot arm6 --duration 20 --out sim/open.csv --json sim/open.json
kill_series simulate-closed - sim/cl.csv sim/cl.json sim/cl.png -- \
  "$smc" simulate --robot cool3 --controller abnftsmc --duration 6 --out sim/cl.csv \
  --json sim/cl.json --plot sim/cl.png
kill_series compare - cmp/abnftsmc.csv cmp/abnftsmc.png cmp/kinematic.csv cmp.json -- \
  "$smc" compare --robot cool3 --duration 3 --out-dir cmp --json cmp.json
kill_series identify - id/identification.yaml id/2026-01-15_10h28m10.fit.csv \
  id/2026-01-15_10h28m10.png id.json -- \
  "$smc" identify --model coulomb-viscous,transfer-function --segment 0 --logs "$xl/2026-01-15_10h28m10.json" \
  "$xl/2026-01-15_10h28m42.json" --holdout "$xl/2026-01-15_10h29m14.json" --out id --json id.json
kill_series tune tune tune/quick.gains.yaml tune/quick.convergence.png tune.json -- \
  "$smc" tune --batch "$src/tune/batches/quick.yaml" --out tune --json tune.json
# The report needs stage outputs: a complete set first.
"$smc" identify --quiet --logs "$xl/2026-01-15_10h28m10.json" --out run/identify-a --json run/identify-a.json
"$smc" compare --robot cool3 --duration 2 --out-dir run/compare --json run/compare.json > /dev/null
kill_series report - run/report/index.html run/report/compare-tracking.png -- \
  "$smc" report run
# The deployment and the recorder write their logs at the end of a run on the virtual bus.
"$smc" virtual-bus --robot cool3 --link bus --duration 600 --baud 1000000 --return-delay-us 0 \
  > bus.log 2>&1 &
bus=$!
trap 'kill $bus 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do [ -e bus ] && break; sleep 0.05; done
for d in 1.0 2.5; do
  kill_at deploy "$d" dep/deploy.csv dep.json -- \
    "$smc" deploy --gains "$src/tune/gains/cool3-abnftsmc.gains.yaml" --port bus --duration 1 \
    --timeout-budget 25 --out dep --json dep.json
  sleep 0.3  # the bus notices the killed client's torque (the watchdog) before the next one
  kill_at record "$d" rec.csv -- \
    "$smc" record --robot cool3 --port bus --joints shoulder --excitation chirp --duration 1 \
    --out rec.csv
  sleep 0.3
done
# A gain file re-stamped in place: killed at once or a little later, it is the old file or
# the new one, both complete.
cp "$src/tune/gains/cool3-tdc.gains.yaml" stamp.gains.yaml
for d in 0.001 0.005 0.02; do
  checked=$((checked + 1))
  "$smc" gains stamp stamp.gains.yaml > /dev/null 2>&1 &
  pid=$!
  sleep "$d"
  kill -9 "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  if ! "$smc" gains check stamp.gains.yaml > /dev/null 2>&1; then
    echo "FAIL gains stamp (kill at ${d} s): stamp.gains.yaml no longer checks"
    failed=$((failed + 1))
  fi
done
kill "$bus" 2>/dev/null || true
wait "$bus" 2>/dev/null || true
# Leftover temporary files are allowed, torn outputs are not. The next run that plots removes
# the scratch directories the killed ones left (their processes gone, once 10 minutes old):
# aged, they must all go with one more plot and one more report.
# The scratch directories of the three prefixes and the reports' staging ones, one per line.
scratch_dirs() {
  find tmp run -maxdepth 1 -mindepth 1 \( -name 'smc-gnuplot-*' -o -name 'smc-plot-*' -o -name 'smc-report-*' -o -name '.report.tmp-*' \) "$@"
}
leftover=$(scratch_dirs | wc -l)
scratch_dirs -exec touch -d '1 hour ago' {} +
"$smc" simulate --robot cool3 --controller abnftsmc --duration 0.5 --out sweep.csv --plot sweep.png \
  > /dev/null 2>&1 || { echo "FAIL: the sweeping run failed"; failed=$((failed + 1)); }
"$smc" report run > /dev/null 2>&1 || { echo "FAIL: the sweeping report failed"; failed=$((failed + 1)); }
left=$(scratch_dirs | wc -l)
echo "scratch directories the killed runs left: $leftover; after one more plot and report: $left"
[ "$left" = 0 ] || { echo "FAIL: $left stale scratch directories not removed:"; \
  scratch_dirs; failed=$((failed + 1)); }
echo "$checked outputs checked after SIGKILL: $old still the previous file, $new complete new" \
  "files, $absent not written; $failed torn; $running of $kills kills found the command" \
  "running ($early_running of the $early_kills timed before the first output)"
[ "$checked" -ge 90 ] || { echo "FAIL: too few outputs checked"; exit 1; }
# The kills timed well before the first output must mostly find the command running (the
# runs vary: a kill can miss when a run is much faster than the one that was measured).
[ $((2 * early_running)) -ge "$early_kills" ] ||
  { echo "FAIL: $early_running of $early_kills early kills found the command running"; exit 1; }
# The kills must have fallen both before and after outputs were written.
[ "$old" -gt 10 ] && [ "$new" -gt 10 ] || { echo "FAIL: the kills did not land mid-run"; exit 1; }
[ "$failed" = 0 ]
