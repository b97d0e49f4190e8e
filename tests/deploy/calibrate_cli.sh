#!/usr/bin/env bash
# End to end on the command line: `smc virtual-bus` serves an arm whose servos carry a known
# calibration (zero_ticks 2500, 2300 mirrored, 1800; gravity off, so that the arm rests at
# home with torque off); `smc calibrate --yes` with a copy of the robot file that has the
# default zero_ticks writes the true ones, and nothing else of the file changes.
#   calibrate_cli.sh SMC SOURCE_DIR WORKDIR
set -euo pipefail
smc="$1"; src="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
cp "$src/plant/robots/cool3.urdf" "$work/"
sed -e 's/^gravity_m_s2: .*/gravity_m_s2: [0, 0, 0]/' \
    -e 's/^home_rad: .*/home_rad: {base_yaw: 0.3, shoulder: 0.6, elbow: 0.9}/' \
    "$src/plant/robots/cool3.yaml" > "$work/mine.yaml"
sed -i 's/  shoulder: {servo: XM430-W350, id: 2}/  shoulder: {servo: XM430-W350, id: 2, direction: -1}  # mirrored/' "$work/mine.yaml"
sed -e 's/id: 1}/id: 1, zero_ticks: 2500}/' -e 's/id: 2, direction: -1}/id: 2, direction: -1, zero_ticks: 2300}/' \
    -e 's/id: 3}/id: 3, zero_ticks: 1800}/' "$work/mine.yaml" > "$work/truth.yaml"
"$smc" virtual-bus --robot "$work/truth.yaml" --link "$work/bus" --duration 20 --baud 1000000 > "$work/bus.log" &
bus=$!
trap 'kill "$bus" 2>/dev/null || true; wait "$bus" 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do [ -e "$work/bus" ] && break; sleep 0.05; done
"$smc" calibrate --port "$work/bus" --robot "$work/mine.yaml" --out "$work/calibrated.yaml" --yes \
  | tee "$work/calibrate.log"
grep -q 'torque will be switched OFF on servos 1, 2, 3: support the arm' "$work/calibrate.log"
# The true zero_ticks, within two ticks; the file otherwise unchanged (comments included).
for joint_true in base_yaw:2500 shoulder:2300 elbow:1800; do
  joint="${joint_true%%:*}"; want="${joint_true##*:}"
  got="$(sed -n "s/^  $joint: {.*zero_ticks: \(-\?[0-9]*\)}.*/\1/p" "$work/calibrated.yaml")"
  [ -n "$got" ] || { echo "no zero_ticks for $joint in calibrated.yaml" >&2; exit 1; }
  diff=$(( got - want )); [ "${diff#-}" -le 2 ] || { echo "$joint: zero_ticks $got, expected $want" >&2; exit 1; }
done
diff <(sed 's/, zero_ticks: -\?[0-9]*}/}/' "$work/calibrated.yaml") "$work/mine.yaml"
# Refused without --yes when stdin is not a terminal; nothing written.
if "$smc" calibrate --port "$work/bus" --robot "$work/mine.yaml" --out "$work/again.yaml" \
     < /dev/null 2> "$work/no-yes.err"; then
  echo "accepted without --yes and without a terminal" >&2; exit 1
fi
grep -q 'stdin is not a terminal' "$work/no-yes.err"
[ ! -e "$work/again.yaml" ]
# The calibrated file loads and serves.
"$smc" virtual-bus --robot "$work/calibrated.yaml" --link "$work/bus2" --duration 0.1 > /dev/null
echo "calibrate against the virtual bus: 1 passed, 0 failed"
