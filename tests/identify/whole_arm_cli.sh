#!/usr/bin/env bash
# The whole-arm chain on the command line: smc excite -> smc simulate (the designed goals, torque
# off a while) -> smc identify --whole-arm (a few iterations) -> the per-joint identification
# file named in a robot file that smc simulate then runs; and the refusals.
#   whole_arm_cli.sh SMC SOURCE_DIR OUT_DIR
set -euo pipefail
smc="$1" src="$2" out="$3"
rm -rf "$out" && mkdir -p "$out"
"$smc" excite --robot cool3 --duration 4 --base-frequency 0.25 --harmonics 3 --candidates 2 \
  --torque-off 2:2.3 --out "$out/design.csv" --quiet
head -1 "$out/design.csv" | grep -qx "t,q_cmd.base_yaw,q_cmd.shoulder,q_cmd.elbow"
common=(--robot cool3 --position-noise 0.0005 --quiet)
"$smc" simulate "${common[@]}" --trajectory "$out/design.csv" --torque-off 2:2.3 --out "$out/train.csv"
"$smc" simulate "${common[@]}" --trajectory steps --duration 3 --hold 0.6 --amplitude 0.3 --seed 2 \
  --out "$out/steps.csv"
"$smc" identify --robot cool3 --whole-arm --iterations 3 --logs "$out/train.csv" \
  --holdout "$out/steps.csv" --out "$out/fit" --json "$out/fit.json" > "$out/fit.txt"
for f in base_yaw shoulder elbow; do test -s "$out/fit/$f.identification.yaml"; done
test -s "$out/fit/whole-arm.yaml" && test -s "$out/fit/train.fit.csv" && test -s "$out/fit/steps.fit.csv"
grep -q "schema: smc-whole-arm/1" "$out/fit/whole-arm.yaml"
grep -q "identifiability: information rank" "$out/fit.txt"
# With --bootstrap, each replica's estimates (a header and one row per replica); a later fit
# into the same directory without it removes them (they would not be that fit's).
"$smc" identify --robot cool3 --whole-arm --iterations 2 --bootstrap 2 --logs "$out/train.csv" \
  --out "$out/boot" --quiet
test "$(wc -l < "$out/boot/bootstrap-replicas.csv")" -eq 3
head -1 "$out/boot/bootstrap-replicas.csv" | grep -q "^replica,iterations,fit_time_s,base_yaw.torque_constant_nm_per_a,"
"$smc" identify --robot cool3 --whole-arm --iterations 2 --logs "$out/train.csv" --out "$out/boot" --quiet
test ! -e "$out/boot/bootstrap-replicas.csv"
# A robot file that names the shoulder's identification runs.
cp "$src/plant/robots/cool3.urdf" "$out/fit/"
sed 's|shoulder: {servo: XM430-W350, id: 2}|shoulder: {servo: XM430-W350, id: 2, identification: shoulder.identification.yaml}|' \
  "$src/plant/robots/cool3.yaml" > "$out/fit/robot.yaml"
grep -q "identification: shoulder.identification.yaml" "$out/fit/robot.yaml"
"$smc" simulate --robot "$out/fit/robot.yaml" --duration 1 --out "$out/identified.csv" --quiet
# Refusals: a one-joint option with --whole-arm, --whole-arm without --robot, a whole-arm option
# without it; none leaves an output behind.
if "$smc" identify --robot cool3 --whole-arm --joint shoulder --logs "$out/train.csv" --out "$out/x" 2> "$out/err1.txt"; then
  echo "--joint with --whole-arm was accepted"; exit 1
fi
grep -q -- "--joint" "$out/err1.txt"
if "$smc" identify --whole-arm --logs "$out/train.csv" --out "$out/x" 2> "$out/err2.txt"; then
  echo "--whole-arm without --robot was accepted"; exit 1
fi
grep -q -- "--robot" "$out/err2.txt"
if "$smc" identify --robot cool3 --joint shoulder --iterations 5 --logs "$out/train.csv" --out "$out/x" 2> "$out/err3.txt"; then
  echo "--iterations without --whole-arm was accepted"; exit 1
fi
grep -q -- "--iterations: an option of --whole-arm" "$out/err3.txt"
# Priors: stated in the text and the summary; a negative spread is refused.
"$smc" identify --robot cool3 --whole-arm --iterations 2 --prior-spread 0.2 --logs "$out/train.csv" \
  --out "$out/prior" > "$out/prior.txt"
grep -q "priors: the robot file's values ± 20%" "$out/prior.txt"
grep -q "priors: {relative_spread: 0.2" "$out/prior/whole-arm.yaml"
if "$smc" identify --robot cool3 --whole-arm --prior-spread -1 --logs "$out/train.csv" --out "$out/x" 2> "$out/err4.txt"; then
  echo "a negative --prior-spread was accepted"; exit 1
fi
grep -q -- "--prior-spread" "$out/err4.txt"
if "$smc" identify --robot cool3 --joint shoulder --prior-spread 0.2 --logs "$out/train.csv" --out "$out/x" 2> "$out/err5.txt"; then
  echo "--prior-spread without --whole-arm was accepted"; exit 1
fi
# The tick model: stated in the text and the summary (the default, then another); an unknown
# one is refused.
grep -q "ticks: staircase" "$out/fit.txt"
grep -q "^ticks: staircase" "$out/fit/whole-arm.yaml"
"$smc" identify --robot cool3 --whole-arm --iterations 1 --ticks none --reading-noise 0.0001 \
  --logs "$out/train.csv" --out "$out/none" > "$out/none.txt"
grep -q "^ticks: none" "$out/none/whole-arm.yaml"
# The readings' model likewise: by default whole ticks after a fitted noise (in the text, the
# summary and the JSON), or after the noise given, or continuous (0); a word other than 'fit'
# is refused.
grep -q "readings: whole ticks after .* mrad of noise (fitted)" "$out/fit.txt"
grep -q "^reading_noise_fitted: true$" "$out/fit/whole-arm.yaml"
grep -q "^reading_noise_stddev_rad: " "$out/fit/whole-arm.yaml"
grep -q '"reading_noise_fitted": true' "$out/fit.json"
grep -q "readings: whole ticks after 0.1 mrad of noise$" "$out/none.txt"
grep -q "^reading_noise_rad: 0.0001$" "$out/none/whole-arm.yaml"
if grep -q "reading_noise_fitted" "$out/none/whole-arm.yaml"; then
  echo "a given reading noise reported as fitted"; exit 1
fi
"$smc" identify --robot cool3 --whole-arm --iterations 1 --reading-noise 0 \
  --logs "$out/train.csv" --out "$out/continuous" > "$out/continuous.txt"
grep -q "readings: continuous" "$out/continuous.txt"
grep -q "^reading_noise_rad: 0$" "$out/continuous/whole-arm.yaml"
if "$smc" identify --robot cool3 --whole-arm --reading-noise auto --logs "$out/train.csv" --out "$out/x" 2> "$out/err9.txt"; then
  echo "--reading-noise auto was accepted"; exit 1
fi
grep -q -- "'auto': expected a noise in 0..0.1 \[rad\] or 'fit'" "$out/err9.txt"
if "$smc" identify --robot cool3 --whole-arm --reading-noise nan --logs "$out/train.csv" --out "$out/x" 2> "$out/err10.txt"; then
  echo "--reading-noise nan was accepted"; exit 1
fi
grep -q -- "'nan': expected a noise in 0..0.1 \[rad\] or 'fit'" "$out/err10.txt"
if "$smc" identify --robot cool3 --whole-arm --reading-noise 0.5 --logs "$out/train.csv" --out "$out/x" 2> "$out/err7.txt"; then
  echo "a reading noise of 0.5 rad was accepted"; exit 1
fi
grep -q -- "--reading-noise" "$out/err7.txt"
if "$smc" identify --robot cool3 --joint shoulder --reading-noise 0.0001 --logs "$out/train.csv" --out "$out/x" 2> "$out/err8.txt"; then
  echo "--reading-noise without --whole-arm was accepted"; exit 1
fi
grep -q -- "--reading-noise" "$out/err8.txt"
if "$smc" identify --robot cool3 --whole-arm --ticks whole --logs "$out/train.csv" --out "$out/x" 2> "$out/err6.txt"; then
  echo "an unknown --ticks was accepted"; exit 1
fi
grep -q -- "--ticks: whole not in {staircase,goals,none}" "$out/err6.txt"
test ! -e "$out/x"
echo "whole-arm cli: ok"
