#!/usr/bin/env bash
# The main job: installs what smc-toolkit needs (Debian packages), builds it, and runs the
# pipeline on the shipped default data, then writes the report:
#   1. identify the XL330 from the shared pendulum logs (fit kp 100/200, validate on kp 400)
#      and each joint of the synthetic cool3 data set (fit the multi-sine, validate on steps);
#   2. the plant open loop (cool3 multi-sine, pendulum1 steps);
#   3. tune cool3's controllers on perturbed scenarios (tune/batches/cool3.yaml) and export
#      the gain files (checked with `smc gains check`); then ABNFTSMC on cool3 as stage 1
#      identified it (OUT/cool3-identified.yaml, tune/batches/cool3-identified.yaml);
#   4. every controller on a held-out scenario (not one it was tuned on), tuned gains where
#      there are some;
#   5. the tuned ABNFTSMC gains deployed over Protocol 2.0 to a virtual bus, and the gains
#      tuned on the identified arm to a virtual bus of that arm;
#   6. OUT/report/index.html (static, gnuplot plots): `smc report OUT`.
#
#   scripts/main-job.sh [--quick] [--batch FILE] [--out DIR] [--skip-install]
#     --quick         a small tuning batch (tune/batches/quick.yaml), for CI: about 90 s
#     --batch FILE    another tuning batch (tune/batches/cool3-long.yaml: 4x the budget)
#     --out DIR       results (default out/)
# Environment (the same, for scripts): SMC_QUICK=1, SMC_OUT=DIR, SMC_SKIP_INSTALL=1.
# Default settings take about 5.5 minutes after the build on a 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${SMC_OUT:-out}"
quick="${SMC_QUICK:-0}"
skip_install="${SMC_SKIP_INSTALL:-0}"
batch=""
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --batch) batch="$2"; shift ;;
    --out) out="$2"; shift ;;
    --skip-install) skip_install=1 ;;
    -h|--help) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "main-job.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
if [ -z "$batch" ]; then
  if [ "$quick" = "1" ]; then batch=tune/batches/quick.yaml; else batch=tune/batches/cool3.yaml; fi
fi
[ -f "$batch" ] || { echo "main-job.sh: --batch $batch: no such file" >&2; exit 2; }
step() { echo; echo "== main job: $*"; }
start=$(date +%s)
if [ "$skip_install" != "1" ]; then step "install the Debian packages"; scripts/install-deps.sh; fi
step "build (Release)"
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"
smc=build/release/apps/smc
mkdir -p "$out"

step "1/6 identify the XL330 (shared pendulum logs)"
xl=datasets/xl330-pendulum/processed
"$smc" identify --model all \
  --logs $xl/2026-01-15_10h28m{10,17,24,32,42,49,57}.json $xl/2026-01-15_10h29m04.json \
  --holdout $xl/2026-01-15_10h29m{14,21,29,37}.json \
  --out "$out/identify-xl330" --json "$out/identify-xl330.json"
step "1/6 identify each cool3 joint (synthetic data set, datasets/synthetic)"
for joint in base_yaw shoulder elbow; do
  "$smc" identify --robot cool3 --joint "$joint" --p-divisor 128 \
    --logs "datasets/synthetic/cool3_${joint}_multisine.csv" \
    --holdout "datasets/synthetic/cool3_${joint}_steps.csv" \
    --out "$out/identify-cool3-$joint" --json "$out/identify-cool3-$joint.json"
done

step "2/6 the plant open loop"
"$smc" simulate --robot cool3 --trajectory multisine --duration 10 \
  --out "$out/cool3_multisine.csv" --json "$out/cool3_multisine.json"
"$smc" simulate --robot pendulum1 --kp 400 --vin 7.4 --trajectory steps --amplitude 0.3 \
  --hold 1 --duration 6 --out "$out/pendulum1_steps.csv" --json "$out/pendulum1_steps.json"

step "3/6 tune ($batch)"
"$smc" tune --batch "$batch" --out "$out/tune" --json "$out/tune.json"
for f in "$out"/tune/*.gains.yaml; do "$smc" gains check "$f"; done
step "3/6 tune ABNFTSMC on cool3 as identified (tune/batches/cool3-identified.yaml)"
# The identified arm's robot file: cool3's, each joint naming its identification of stage 1
# (paths relative to the robot file), the URDF the shipped one.
sed -e "s|^urdf: .*|urdf: $PWD/plant/robots/cool3.urdf|" \
  -e "s|^  \([a-z_]*\): {servo: \(.*\)}\$|  \1: {servo: \2, identification: identify-cool3-\1/identification.yaml}|" \
  plant/robots/cool3.yaml > "$out/cool3-identified.yaml"
[ "$(grep -c 'identification: identify-cool3-' "$out/cool3-identified.yaml")" = 3 ] ||
  { echo "main job: $out/cool3-identified.yaml does not name the 3 identifications" >&2; exit 1; }
"$smc" tune --batch tune/batches/cool3-identified.yaml --robot "$out/cool3-identified.yaml" \
  --out "$out/tune-identified" --json "$out/tune-identified.json"
identified_gains="$out/tune-identified/cool3-identified-abnftsmc.gains.yaml"
"$smc" gains check "$identified_gains"

step "4/6 every controller on a held-out scenario"
# Not one of the tuning scenarios: its own seed, frequencies, payload and latency.
"$smc" compare --robot cool3 --gains "$out"/tune/*.gains.yaml --duration 8 \
  --frequencies 0.3,0.55,1.1 --payload-scale 1.5 --latency 0.003 --position-noise 0.0005 \
  --seed 1001 --json "$out/compare.json" --out-dir "$out/compare"

step "5/6 deploy the tuned ABNFTSMC gains to a virtual bus (Protocol 2.0 on a pseudo-terminal)"
gains=""
for f in "$out"/tune/*.gains.yaml; do
  if grep -q '^controller: abnftsmc' "$f"; then gains="$f"; fi
done
[ -n "$gains" ] || gains=tune/gains/cool3-abnftsmc.gains.yaml
rm -f "$out/virtual-bus"
# The servos as the deployment uses them: 1 Mbps and no return delay (the factory's 57,600 bps
# and 500 µs would not fit a 2 ms period); a real arm is configured so once, in Dynamixel Wizard.
"$smc" virtual-bus --robot cool3 --link "$out/virtual-bus" --duration 30 --baud 1000000 \
  --return-delay-us 0 > "$out/virtual-bus.log" &
bus=$!
bus2=""
trap 'kill $bus $bus2 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do [ -e "$out/virtual-bus" ] && break; sleep 0.05; done
# A safe stop (exit 3: a servo missed its replies while the machine was busy, say) is what the
# runtime is for: the summary and the report say why; any other failure ends the main job.
rc=0
"$smc" deploy --gains "$gains" --port "$out/virtual-bus" --duration 5 --timeout-budget 25 \
  --out "$out/deploy" --json "$out/deploy.json" || rc=$?
if [ "$rc" = 3 ]; then
  echo "main job: the deployment stopped safely before the end (see $out/deploy.json)" >&2
elif [ "$rc" != 0 ]; then
  exit "$rc"
fi
kill "$bus" 2>/dev/null || true
wait "$bus" 2>/dev/null || true
# The gains tuned on the identified arm, on a virtual bus that simulates that arm.
rm -f "$out/virtual-bus-identified"
"$smc" virtual-bus --robot "$out/cool3-identified.yaml" --link "$out/virtual-bus-identified" \
  --duration 30 --baud 1000000 --return-delay-us 0 > "$out/virtual-bus-identified.log" &
bus2=$!
for _ in $(seq 1 100); do [ -e "$out/virtual-bus-identified" ] && break; sleep 0.05; done
rc=0
"$smc" deploy --gains "$identified_gains" --port "$out/virtual-bus-identified" --duration 3 \
  --timeout-budget 25 --out "$out/deploy-identified" --json "$out/deploy-identified.json" || rc=$?
if [ "$rc" = 3 ]; then
  echo "main job: the identified arm's deployment stopped safely before the end" \
    "(see $out/deploy-identified.json)" >&2
elif [ "$rc" != 0 ]; then
  exit "$rc"
fi
kill "$bus2" 2>/dev/null || true
wait "$bus2" 2>/dev/null || true

step "6/6 the report"
"$smc" report "$out"
echo
echo "main job: done in $(( $(date +%s) - start )) s; open $out/report/index.html"
