#!/usr/bin/env bash
# Strong scaling of `smc tune` on MPI (docs/tune.md, "On MPI"): the same batch on 1 rank x 1
# thread and on 2 ranks x 1 thread, side by side; prints each wall time, the parallel
# efficiency T1 / (2 T2), rank 0's time in MPI calls per evaluation, the time of one round's
# messages alone, and checks that both runs wrote byte-identical gain files.
# The same batch on 1 rank x 2 threads too: what the two cores give at that moment without
# MPI (the ceiling for 2 ranks).
#   scripts/tune-scaling.sh [--build DIR] [--batch FILE] [--job NAME] [--out DIR] [--repeat K]
# Defaults: build/release, tune/batches/cool3.yaml, every job, build/tune-scaling, 1. A
# benchmark, not a test: other work on the machine slows the 2-rank run most (each round waits
# for both ranks), so with --repeat K the two runs alternate K times and each keeps its
# fastest.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build/release; batch=tune/batches/cool3.yaml; job=""; out=build/tune-scaling; repeat=1
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --batch) batch="$2"; shift 2 ;;
    --job) job="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --repeat) repeat="$2"; shift 2 ;;
    *) echo "usage: $0 [--build DIR] [--batch FILE] [--job NAME] [--out DIR] [--repeat K]" >&2; exit 2 ;;
  esac
done
smc="$build/apps/smc"
[ -x "$smc" ] || { echo "$0: $smc: build it first (cmake --build $build)" >&2; exit 2; }
source tests/tune/mpi_common.sh
job_args=(); [ -n "$job" ] && job_args=(--job "$job")
rm -rf "$out"; mkdir -p "$out"
run() {  # run NAME RANKS THREADS: into OUT/NAME, its summary OUT/NAME.json
  local name="$1" n="$2" threads="$3"
  rm -rf "${out:?}/$name"
  mpi "$n" "$smc" tune --batch "$batch" "${job_args[@]}" --out "$out/$name" --threads "$threads" \
    --json "$out/$name.json" --quiet
}
keep_fastest() {  # keep_fastest NAME TRY: OUT/NAME.json becomes TRY's if it is faster
  local name="$1" try="$2"
  if [ ! -e "$out/$name.json" ] || python3 -c "import json, sys
a, b = (json.load(open(f))['wall_time_s'] for f in sys.argv[1:])
sys.exit(0 if b < a else 1)" "$out/$name.json" "$out/$try.json"; then
    rm -rf "${out:?}/$name"; mv "$out/$try" "$out/$name"; mv "$out/$try.json" "$out/$name.json"
  fi
  rm -rf "${out:?}/$try" "$out/$try.json"
}
echo "batch $batch ${job:+job $job }on $(nproc) cores, $(mpirun --version | head -1); load: $(cut -d' ' -f1-3 /proc/loadavg)"
for k in $(seq 1 "$repeat"); do
  run try1 1 1; keep_fastest np1 try1
  run try2 2 1; keep_fastest np2 try2
  run try3 1 2; keep_fastest threads2 try3
  echo "  run $k of $repeat done; load: $(cut -d' ' -f1-3 /proc/loadavg)"
done
for f in "$out"/np1/*.gains.yaml; do
  for other in np2 threads2; do
    cmp "$f" "$out/$other/$(basename "$f")" || { echo "FAIL: $other: $(basename "$f") differs"; exit 1; }
  done
done
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
s1, s2, st = (json.load(open(f"{out}/{n}.json")) for n in ("np1", "np2", "threads2"))
T1, T2, Tt = s1["wall_time_s"], s2["wall_time_s"], st["wall_time_s"]
evals = sum(j["evaluations"] - j["evaluations_from_checkpoint"] for j in s2["jobs"])
print(f"1 rank  x 1 thread: {T1:8.1f} s")
print(f"2 ranks x 1 thread: {T2:8.1f} s")
print(f"1 rank  x 2 threads: {Tt:7.1f} s (the same two cores shared by threads, no MPI)")
print(f"speed-up {T1 / T2:.3f}, parallel efficiency {T1 / (2 * T2):.3f} "
      f"(2 threads: {T1 / (2 * Tt):.3f}; 2 ranks against 2 threads: {Tt / T2:.3f})")
print(f"{evals} tuning evaluations, {s2['communication_rounds']} rounds (scoring included); "
      f"rank 0 in MPI calls {s2['communication_s']:.3f} s: "
      f"{1e3 * s2['communication_s'] / s2['communication_rounds']:.3f} ms per round "
      f"(waiting for rank 1 included); one round's messages alone "
      f"{1e6 * s2['round_messages_s']:.1f} us")
print("gain files identical")
# The model (docs/tune.md, "On MPI"): a run on N ranks of one core each takes
#   T(N) = T0 + t_task * sum over rounds r of ceil(tasks_r / N) + R * c2 * log2(N)
# T0 what does not divide (preparing the jobs, rank 0's optimiser, checkpoint and files:
# the 1-rank run's wall time outside its rounds), t_task one (candidate, scenario) simulation
# (the 1-rank run's time in rounds over its tasks), R rounds, c2 one round's messages on
# 2 ranks (measured after the 2-rank run), grown as log2 N (tree broadcast and gather of a few
# kilobytes at most). The N = 2 line checks the model against the measured run.
import math
rounds = s2["round_tasks"]
W = sum(t * r for t, r in rounds)
R = sum(r for _, r in rounds)
c1, c2 = s1["round_messages_s"], s2["round_messages_s"]
T1, T2 = s1["wall_time_s"], s2["wall_time_s"]
T0 = T1 - s1["rounds_s"]
t_task = (s1["rounds_s"] - R * c1) / W
print(f"model: {W} tasks in {R} rounds (at most {max(t for t, _ in rounds)} tasks), "
      f"t_task {1e3 * t_task:.2f} ms, T0 {T0:.1f} s, c2 {1e6 * c2:.1f} us")
for n in (2, 4, 8, 16, 32, 64):
    tn = T0 + t_task * sum(math.ceil(t / n) * r for t, r in rounds) + R * c2 * math.log2(n)
    check = f" (measured {T2:.1f} s, efficiency {T1 / (2 * T2):.3f})" if n == 2 else ""
    print(f"  N = {n:2d}: T {tn:7.1f} s, speed-up {T1 / tn:5.2f}, efficiency {T1 / (n * tn):.3f}{check}")
PY
