#!/usr/bin/env bash
# The gain files of a batch are byte-identical run in one process and under mpirun on 1, 2 and
# 3 ranks, with 1 or 2 threads per rank (docs/tune.md, "On MPI").
#   mpi_identical.sh SMC BATCH WORKDIR
set -euo pipefail
smc="$1"; batch="$2"; work="$3"
source "$(dirname "$0")/mpi_common.sh"
rm -rf "$work"; mkdir -p "$work"
"$smc" tune --batch "$batch" --out "$work/serial" --threads 2 --quiet
runs=0
for setup in "1 2" "2 1" "3 1" "3 2"; do
  read -r n threads <<< "$setup"
  out="$work/np$n-t$threads"
  mpi "$n" "$smc" tune --batch "$batch" --out "$out" --threads "$threads" --json "$out.json" > "$out.log"
  grep -q "\"ranks\": $n" "$out.json" || { echo "FAIL: $out.json does not say $n ranks"; exit 1; }
  for f in "$work"/serial/*.gains.yaml; do
    if ! cmp "$f" "$out/$(basename "$f")"; then
      echo "FAIL: $(basename "$f") differs with $n ranks x $threads threads"
      diff "$f" "$out/$(basename "$f")" || true
      exit 1
    fi
  done
  runs=$((runs + 1))
done
grep "rank 0 spent" "$work/np3-t1.log"
echo "gain files identical: serial and $runs MPI runs"
