#!/usr/bin/env bash
# End to end on the command line: `smc virtual-bus` on a pty and `smc deploy` of the shipped
# cool3 gain file against it for 5 s, then `smc record` with 0.1 s of torque off.
#   deploy_cli.sh SMC GAINS WORKDIR
set -euo pipefail
smc="$1"; gains="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
# The servos as the deployment configures them (1 Mbps, no return delay; factory: 57,600, 500 µs).
"$smc" virtual-bus --robot cool3 --link "$work/bus" --duration 20 --baud 1000000 \
  --return-delay-us 0 --json "$work/bus.json" > "$work/bus.log" &
bus=$!
trap 'kill "$bus" 2>/dev/null || true' EXIT  # a failing step must not leave the bus running
for _ in $(seq 1 100); do [ -e "$work/bus" ] && break; sleep 0.05; done
"$smc" deploy --gains "$gains" --port "$work/bus" --duration 5 --timeout-budget 25 --out "$work" --json "$work/deploy.json"
"$smc" record --port "$work/bus" --robot cool3 --duration 2 --torque-off 1:1.1 --out "$work/rec.csv"
kill "$bus" 2>/dev/null || true
wait "$bus" 2>/dev/null || true
grep -q '"completed": true' "$work/deploy.json"
grep -q '"goals_outside_limits": 0' "$work/deploy.json"
grep -q '"baud_mismatches": 0' "$work/bus.json"
# The recording's rows with torque off on every joint: 1.0 <= t < 1.1 at 5 ms, 20 rows.
off_rows=$(awk -F, '/^#/ {next} !h {for (i = 1; i <= NF; ++i) if ($i ~ /^torque_enable\./) c[i] = 1; h = 1; next}
  {all = 1; for (i in c) if ($i != 0) all = 0; n += all} END {print n + 0}' "$work/rec.csv")
[ "$off_rows" -eq 20 ] || { echo "record --torque-off 1:1.1: $off_rows rows with torque off, expected 20" >&2; exit 1; }
echo "deploy and record against the virtual bus: 2 passed, 0 failed"
