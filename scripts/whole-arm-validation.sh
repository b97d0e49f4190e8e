#!/usr/bin/env bash
# The whole-arm identification against known truth (docs/identify.md, "Whole arm"): the robot's
# Bullet plant (cool3, or arm6 with --robot arm6) run with servo values and a payload the robot
# file does not state (k_t +8%, R −5%, armature +20%, friction +30%, payload +30% and its centre
# of mass moved by (1, 0, 1.5) cm), quantised, 2 ms late, 0.5 mrad of sensor noise, integrated
# at 10 Heun steps per firmware tick (the continuous arm: at one step per tick the plant is
# itself 0.03-0.07 mrad RMS off it on cool3, 0.10-0.18 on arm6, more than the fit's rollout;
# --plant-substeps 1 for that). Training: three 20 s `smc excite` designs (60 s; torque off
# 0.3 s in the third); held out: steps and a chirp (other trajectory classes). Every noise
# seed gives one whole-arm fit and the one-joint fits (`--robot R --joint J --model stribeck`)
# on the same logs; one more whole-arm fit is made to the mean of the seeds' training logs
# (scripts/average-logs.py: the noise averaged out); the table and the spread over seeds are
# printed by scripts/whole-arm-table.py.
#   scripts/whole-arm-validation.sh [--robot cool3|arm6] [--seeds N] [--first-seed K] [--out DIR]
#       [--smc PATH]            (seeds K..K+N-1, default K = 1: more seeds for an earlier run's
#                                DIR with --first-seed N+1, the table then over seeds 1..K+N-1)
#       [--fit-option OPT]...   (passed to the whole-arm fit, e.g. --ticks=none)
#       [--sim-option OPT]...   (passed to the plant, e.g. --no-quantize, or
#                                --encoder-noise-in-firmware: then no fit to the seeds' mean)
#       [--whole-only]          (no one-joint fits)
#       [--plant-substeps N]    (the plant's Heun steps per firmware tick, default 10)
#       [--noise RAD]           (the readings' Gaussian noise before their rounding, default
#                                0.0005; the shared XL330 logs at rest suggest far less)
#       [--train-torque-off D:START:END[:JOINT,...]]...  (more torque off in training log D,
#                                1..3, as `smc simulate --torque-off`; the designs unchanged)
#       [--excite-option OPT]... (passed to the three `smc excite` designs, e.g. --amplitude,
#                                --criterion; default: 8 candidates, ranked by ln det)
#       [--excite-coast JOINT]   (each design coasts JOINT where `smc excite --coast` picks, its
#                                4 intervals of 0.5 s scored with the design and simulated)
#       [--design-seeds A,B,C]   (the three designs' `smc excite --seed`, default 1,2,3)
#       [--sequential]           (design 2 scored together with design 1's simulated log, and
#                                design 3 with both: `smc excite --given`)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seeds=3
first_seed=1
robot=cool3
out=""
fit_options=()
sim_options=()
whole_only=0
substeps=10
noise=0.0005
train_off=()
excite_options=()
excite_coast=""
design_seeds=1,2,3
sequential=0
smc="$root/build/release/apps/smc"
while [ $# -gt 0 ]; do
  case "$1" in
    --robot) robot="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --first-seed) first_seed="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --smc) smc="$2"; shift 2 ;;
    --fit-option) fit_options+=("$2"); shift 2 ;;
    --sim-option) sim_options+=("$2"); shift 2 ;;
    --whole-only) whole_only=1; shift ;;
    --plant-substeps) substeps="$2"; shift 2 ;;
    --noise) noise="$2"; shift 2 ;;
    --train-torque-off) train_off+=("$2"); shift 2 ;;
    --excite-option) excite_options+=("$2"); shift 2 ;;
    --excite-coast) excite_coast="$2"; shift 2 ;;
    --sequential) sequential=1; shift ;;
    --design-seeds) design_seeds="$2"; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/{/^set -euo/!p}' "$0"; exit 0 ;;
    *) echo "whole-arm-validation.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
case "$first_seed" in
  '' | *[!0-9]* | 0) echo "whole-arm-validation.sh: --first-seed K with K >= 1, not '$first_seed'" >&2; exit 2 ;;
esac
for t in ${train_off[@]+"${train_off[@]}"}; do
  case "$t" in
    [123]:*:*) ;;
    *) echo "whole-arm-validation.sh: --train-torque-off D:START:END[:JOINT,...] with D 1..3, not '$t'" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || out="$root/build/whole-arm-validation-$robot"
mkdir -p "$out"
cp "$root/plant/robots/$robot.urdf" "$out/"
case "$robot" in
  cool3)
    joints=(base_yaw shoulder elbow)
    sed -e 's/mass_kg: 0.2$/mass_kg: 0.26/' -e 's/com_m: \[0, 0, 0.22\]/com_m: [0.01, 0, 0.235]/' \
      -e 's/torque_constant_nm_per_a: 1.78/torque_constant_nm_per_a: 1.9224/' \
      -e 's/resistance_ohm: 5.2/resistance_ohm: 4.94/' -e 's/armature_kg_m2: 0.008/armature_kg_m2: 0.0096/' \
      -e 's/coulomb_nm: 0.08, static_nm: 0.12/coulomb_nm: 0.104, static_nm: 0.156/' \
      -e 's/viscous_nm_s_per_rad: 0.03/viscous_nm_s_per_rad: 0.039/' \
      "$root/plant/robots/cool3.yaml" > "$out/truth.yaml"
    grep -q "mass_kg: 0.26" "$out/truth.yaml" || { echo "truth robot not written" >&2; exit 1; }
    xm='{"torque_constant_nm_per_a": 1.9224, "resistance_ohm": 4.94, "armature_kg_m2": 0.0096, "coulomb_nm": 0.104, "static_nm": 0.156, "viscous_nm_s_per_rad": 0.039}'
    echo "{\"payload_mass_kg\": 0.26, \"joints\": {\"base_yaw\": $xm, \"shoulder\": $xm, \"elbow\": $xm}}" > "$out/truth.json"
    ;;
  arm6)
    joints=(j1_yaw j2_shoulder j3_elbow j4_wrist_roll j5_wrist_pitch j6_wrist_roll)
    sed -e 's/mass_kg: 0.1, com_m: \[0, 0, 0.05\]/mass_kg: 0.13, com_m: [0.01, 0, 0.065]/' \
      -e 's/torque_constant_nm_per_a: 1.78/torque_constant_nm_per_a: 1.9224/' \
      -e 's/resistance_ohm: 5.2/resistance_ohm: 4.94/' -e 's/armature_kg_m2: 0.008/armature_kg_m2: 0.0096/' \
      -e 's/coulomb_nm: 0.08, static_nm: 0.12/coulomb_nm: 0.104, static_nm: 0.156/' \
      -e 's/viscous_nm_s_per_rad: 0.03}/viscous_nm_s_per_rad: 0.039}/' \
      -e 's/torque_constant_nm_per_a: 1.07/torque_constant_nm_per_a: 1.1556/' \
      -e 's/resistance_ohm: 7.9/resistance_ohm: 7.505/' -e 's/armature_kg_m2: 0.003/armature_kg_m2: 0.0036/' \
      -e 's/coulomb_nm: 0.04, static_nm: 0.06/coulomb_nm: 0.052, static_nm: 0.078/' \
      -e 's/viscous_nm_s_per_rad: 0.015}/viscous_nm_s_per_rad: 0.0195}/' \
      "$root/plant/robots/arm6.yaml" > "$out/truth.yaml"
    for v in "mass_kg: 0.13" "resistance_ohm: 7.505" "viscous_nm_s_per_rad: 0.0195" "viscous_nm_s_per_rad: 0.039"; do
      grep -q "$v" "$out/truth.yaml" || { echo "truth robot not written ($v)" >&2; exit 1; }
    done
    xm='{"torque_constant_nm_per_a": 1.9224, "resistance_ohm": 4.94, "armature_kg_m2": 0.0096, "coulomb_nm": 0.104, "static_nm": 0.156, "viscous_nm_s_per_rad": 0.039}'
    xl='{"torque_constant_nm_per_a": 1.1556, "resistance_ohm": 7.505, "armature_kg_m2": 0.0036, "coulomb_nm": 0.052, "static_nm": 0.078, "viscous_nm_s_per_rad": 0.0195}'
    echo "{\"payload_mass_kg\": 0.13, \"joints\": {\"j1_yaw\": $xm, \"j2_shoulder\": $xm, \"j3_elbow\": $xm, \"j4_wrist_roll\": $xl, \"j5_wrist_pitch\": $xl, \"j6_wrist_roll\": $xl}}" > "$out/truth.json"
    ;;
  *) echo "whole-arm-validation.sh: --robot cool3 or arm6, not '$robot'" >&2; exit 2 ;;
esac
# The designs are made on the nominal robot (what a user has before identifying).
candidates=(--candidates 8)
for o in ${excite_options[@]+"${excite_options[@]}"}; do
  case "$o" in --candidates | --candidates=*) candidates=() ;; esac
done
IFS=, read -r -a dseed <<< "$design_seeds"
case "$design_seeds" in
  *[!0-9,]* | *,,* | ,* | *,) dseed=() ;;
esac
[ "${#dseed[@]}" = 3 ] || { echo "whole-arm-validation.sh: --design-seeds A,B,C (three whole numbers), not '$design_seeds'" >&2; exit 2; }
for d in 1 2 3; do
  extra=()
  [ "$d" = 3 ] && extra=(--torque-off 12:12.3)
  [ -n "$excite_coast" ] && extra+=(--coast "$excite_coast")
  # Sequential: scored with the earlier designs' logs on the nominal arm (what excite simulated).
  if [ "$sequential" = 1 ] && [ "$d" -gt 1 ]; then
    extra+=(--given)
    for e in $(seq 1 $((d - 1))); do extra+=("$out/design$e.sim.csv"); done
  fi
  [ "$sequential" = 1 ] && extra+=(--simulated-log "$out/design$d.sim.csv")
  "$smc" excite --robot "$robot" --duration 20 --seed "${dseed[$((d - 1))]}" ${candidates[@]+"${candidates[@]}"} ${extra[@]+"${extra[@]}"} \
    ${excite_options[@]+"${excite_options[@]}"} --out "$out/design$d.csv" 2> "$out/design$d.log" > "$out/design$d.txt" \
    || { cat "$out/design$d.log" >&2; exit 1; }
  # The coasts it picked, as it prints them for smc record (the fall of design 3 has no joint).
  if [ -n "$excite_coast" ]; then
    picked=0
    for c in $(grep -o -- "--torque-off [0-9.]*:[0-9.]*:[A-Za-z0-9_,]*" "$out/design$d.txt" | cut -d' ' -f2); do
      train_off+=("$d:$c")
      picked=$((picked + 1))
    done
    [ "$picked" -gt 0 ] || { echo "whole-arm-validation.sh: design $d: no coasts found in smc excite's output ($out/design$d.txt; not with --quiet)" >&2; exit 1; }
  fi
done
last_seed=$((first_seed + seeds - 1))
for s in $(seq "$first_seed" "$last_seed"); do
  dir="$out/seed$s"
  mkdir -p "$dir"
  common=(--robot "$out/truth.yaml" --position-noise "$noise" --latency 0.002 --quiet
    --substeps "$substeps"
    ${sim_options[@]+"${sim_options[@]}"})
  for d in 1 2 3; do
    off=()
    [ "$d" = 3 ] && off=(--torque-off 12:12.3)
    for t in ${train_off[@]+"${train_off[@]}"}; do
      case "$t" in
        "$d":*) off+=(--torque-off "${t#*:}") ;;
        [123]:*) ;;
        *) echo "whole-arm-validation.sh: --train-torque-off D:START:END[:JOINT,...] with D 1..3, not '$t'" >&2; exit 2 ;;
      esac
    done
    "$smc" simulate "${common[@]}" --seed "$((100 * s + d))" --trajectory "$out/design$d.csv" \
      ${off[@]+"${off[@]}"} --out "$dir/train$d.csv"
  done
  "$smc" simulate "${common[@]}" --seed "$((100 * s + 4))" --trajectory steps --amplitude 0.4 \
    --hold 0.8 --duration 8 --out "$dir/steps.csv"
  "$smc" simulate "${common[@]}" --seed "$((100 * s + 5))" --trajectory chirp --amplitude 0.3 \
    --chirp-start 0.2 --chirp-end 2 --duration 10 --out "$dir/chirp.csv"
  train=("$dir/train1.csv" "$dir/train2.csv" "$dir/train3.csv")
  held=("$dir/steps.csv" "$dir/chirp.csv")
  echo "== seed $s: whole arm"
  "$smc" identify --robot "$robot" --whole-arm ${fit_options[@]+"${fit_options[@]}"} --logs "${train[@]}" --holdout "${held[@]}" \
    --out "$dir/whole-arm" --json "$dir/whole-arm.json" | tee "$dir/whole-arm.txt"
  if [ "$whole_only" = 1 ]; then
    rm -rf "$dir"/one-*  # an earlier run's one-joint fits were of other logs
    continue
  fi
  for j in "${joints[@]}"; do
    echo "== seed $s: one joint, $j"
    "$smc" identify --robot "$robot" --joint "$j" --model stribeck --segment 0 \
      --logs "${train[@]}" --holdout "${held[@]}" --out "$dir/one-$j" \
      --json "$dir/one-$j.json" --quiet
  done
done
# The seeds' logs differ only in their noise (the plant's firmware reads the noise-free
# encoder): their mean is the plant's motion plus the mean of the rounded noisy reading, the
# noise's variance divided by the seeds. The whole arm fitted to it shows where the estimator
# converges as the noise averages out: a bias of the model, not of one noise draw.
rm -rf "$out/average"
noise_in_firmware=0
for o in ${sim_options[@]+"${sim_options[@]}"}; do
  [ "$o" = "--encoder-noise-in-firmware" ] && noise_in_firmware=1
done
if [ "$noise_in_firmware" = 1 ]; then
  # The firmware acts on the noise: the seeds' runs differ in their motion, not only in their
  # readings, and their mean is no plant's run.
  echo "== no fit to the mean of the seeds' logs: with the noise in the firmware each seed's arm moves differently"
elif [ "$last_seed" -ge 2 ]; then
  mkdir -p "$out/average"
  for d in 1 2 3; do
    logs=()
    for s in $(seq 1 "$last_seed"); do logs+=("$out/seed$s/train$d.csv"); done
    python3 "$root/scripts/average-logs.py" "$out/average/train$d.csv" "${logs[@]}"
  done
  echo "== the mean of the $last_seed seeds' training logs: whole arm"
  "$smc" identify --robot "$robot" --whole-arm ${fit_options[@]+"${fit_options[@]}"} \
    --logs "$out/average/train1.csv" "$out/average/train2.csv" "$out/average/train3.csv" \
    --out "$out/average/whole-arm" --json "$out/average/whole-arm.json" --quiet
fi
python3 "$root/scripts/whole-arm-table.py" "$out" "$last_seed"
