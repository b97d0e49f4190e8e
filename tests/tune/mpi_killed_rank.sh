#!/usr/bin/env bash
# A rank killed with SIGKILL mid-run ends the MPI run (no hang) with a non-zero exit and a
# clear message, leaves no gain file and a valid checkpoint; the batch resumed on another
# number of ranks ends with the same gain file, byte for byte, as an uninterrupted serial run,
# and its checkpoint holds each evaluation once. RANK (default 1) is the one killed: rank 0
# too, the one that owns the optimiser, the checkpoint and the files (it can say nothing
# then: mpirun names it, and a checkpoint line it was writing is dropped on resume).
#   mpi_killed_rank.sh SMC BATCH WORKDIR [RANK]
set -euo pipefail
smc="$1"; batch="$2"; work="$3"; victim="${4:-1}"
source "$(dirname "$0")/mpi_common.sh"
rm -rf "$work"; mkdir -p "$work"
"$smc" tune --batch "$batch" --out "$work/straight" --quiet
mpi 3 "$smc" tune --batch "$batch" --out "$work/killed" --threads 1 > "$work/killed.log" 2>&1 &
launcher=$!
# The rank's process: a descendant of mpirun whose environment says OMPI_COMM_WORLD_RANK=RANK.
rank1=""
for _ in $(seq 1 600); do
  lines=$(cat "$work"/killed/*.checkpoint.jsonl 2>/dev/null | wc -l || true)
  if [ "${lines:-0}" -ge 10 ]; then
    for p in $(pgrep -P "$launcher") $(pgrep -P "$(pgrep -P "$launcher" | tr '\n' ',' | sed 's/,$//')" 2>/dev/null); do
      if tr '\0' '\n' < "/proc/$p/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$victim"; then
        rank1=$p
      fi
    done
    break
  fi
  sleep 0.05
done
[ -n "$rank1" ] || { echo "FAIL: rank $victim not found"; kill "$launcher"; exit 1; }
kill -9 "$rank1"
status=0
for _ in $(seq 1 600); do kill -0 "$launcher" 2>/dev/null || break; sleep 0.05; done
if kill -0 "$launcher" 2>/dev/null; then
  echo "FAIL: the run still goes 30 s after rank $victim died"; kill "$launcher"; exit 1
fi
wait "$launcher" || status=$?
killed_lines=$(cat "$work"/killed/*.checkpoint.jsonl | wc -l)
cat "$work/killed.log"
[ "$status" -ne 0 ] || { echo "FAIL: exit status 0 after a rank died"; exit 1; }
grep -q "rank $victim .*exited on signal 9" "$work/killed.log" ||
  { echo "FAIL: mpirun does not name rank $victim"; exit 1; }
if [ "$victim" != 0 ]; then
  grep -q "smc tune (rank 0): stopped .*run the same command again" "$work/killed.log" ||
    { echo "FAIL: rank 0 does not say how to resume"; exit 1; }
fi
if ls "$work"/killed/ | grep -q "gains.yaml"; then
  echo "FAIL: a gain file (or its temporary) after the kill"; ls "$work/killed"; exit 1
fi
mpi 2 "$smc" tune --batch "$batch" --out "$work/killed" --threads 1 --quiet
for f in "$work"/straight/*.gains.yaml; do
  cmp "$f" "$work/killed/$(basename "$f")" || { echo "FAIL: resumed gain file differs"; exit 1; }
done
a=$(cat "$work"/straight/*.checkpoint.jsonl | wc -l)
b=$(cat "$work"/killed/*.checkpoint.jsonl | wc -l)
if [ "$a" != "$b" ]; then echo "FAIL: checkpoint lines $b after resume, $a uninterrupted"; exit 1; fi
echo "rank $victim killed after $killed_lines of $a evaluations (exit $status); resumed on 2 ranks: same gain file"
