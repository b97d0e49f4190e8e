#!/usr/bin/env bash
# End to end on the command line: `smc virtual-bus` on a pty and `smc deploy` of the shipped
# cool3 gain file against it for 5 s.   deploy_cli.sh SMC GAINS WORKDIR
set -euo pipefail
smc="$1"; gains="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
# The servos as the deployment configures them (1 Mbps, no return delay; factory: 57,600, 500 µs).
"$smc" virtual-bus --robot cool3 --link "$work/bus" --duration 12 --baud 1000000 \
  --return-delay-us 0 --json "$work/bus.json" > "$work/bus.log" &
bus=$!
for _ in $(seq 1 100); do [ -e "$work/bus" ] && break; sleep 0.05; done
"$smc" deploy --gains "$gains" --port "$work/bus" --duration 5 --timeout-budget 25 --out "$work" --json "$work/deploy.json"
kill "$bus" 2>/dev/null || true
wait "$bus" 2>/dev/null || true
grep -q '"completed": true' "$work/deploy.json"
grep -q '"goals_outside_limits": 0' "$work/deploy.json"
grep -q '"baud_mismatches": 0' "$work/bus.json"
echo "deploy against the virtual bus: 1 passed, 0 failed"
