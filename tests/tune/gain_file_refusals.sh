#!/usr/bin/env bash
# `smc gains check` refuses every kind of bad gain file with a precise message, and `smc gains
# stamp` refuses to stamp one that is invalid (the same message; the file is left unchanged).
#   gain_file_refusals.sh SMC BATCH WORKDIR
set -uo pipefail
smc="$1"; batch="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
"$smc" tune --batch "$batch" --out "$work" --quiet || exit 1
good="$work/quick.gains.yaml"
"$smc" gains check "$good" > /dev/null || { echo "FAIL: the tuned file is refused"; exit 1; }
passed=0; failed=0
expect() {  # expect NAME EXPECTED-MESSAGE SED-EXPRESSION [stamp]
  local f="$work/$1.yaml"
  sed -e "$3" "$good" > "$f"
  if [ "${4:-}" = stamp ]; then
    local before; before=$(cksum < "$f")
    local sout; sout=$("$smc" gains stamp "$f" 2>&1); local src=$?
    if [ $src -eq 0 ] || ! grep -qF -- "$2" <<< "$sout" || [ "$(cksum < "$f")" != "$before" ]; then
      failed=$((failed+1)); echo "FAIL $1: gains stamp: rc=$src: $sout"
    else
      passed=$((passed+1))
    fi
    return  # unstamped, `gains check` stops at the checksum (the case below)
  fi
  local out; out=$("$smc" gains check "$f" 2>&1); local rc=$?
  if [ $rc -ne 0 ] && grep -qF -- "$2" <<< "$out"; then passed=$((passed+1)); else
    failed=$((failed+1)); echo "FAIL $1: rc=$rc: $out"; fi
}
expect gamma2 "gamma2[0] = 2.3, expected 1 < gamma2 < 2" 's/^  gamma2: .*/  gamma2: 2.3/' stamp
expect gamma1 "expected gamma1 > gamma2" 's/^  gamma1: .*/  gamma1: 1.05/' stamp
expect negative "lambda1[0] = -2, expected > 0" 's/^  lambda1: .*/  lambda1: -2/' stamp
expect joints "2 joints [base_yaw, shoulder], the robot cool3 has 3" 's/^joints: .*/joints: [base_yaw, shoulder]/' stamp
expect schema "unknown or missing schema version" 's/^schema: .*/schema: smc-gains\/9/' stamp
expect checksum "content checksum" 's/^  k_r: \(.*\)/  k_r: 1\1/'
expect truncated "no checksum line (a truncated copy?" '/^  phi:/,$d'
echo "$passed passed, $failed failed"
[ $failed -eq 0 ]
