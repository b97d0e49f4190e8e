#!/usr/bin/env bash
# The identification feeds the rest, at the command line: a robot file whose shoulder names an
# identification, a small batch tuned on it (`smc tune --robot`), `smc gains check` accepting
# the gain file, then refusing it once the identification or the robot file changes, and
# noting that a gain file without robot_hash is not compared.
#   identified_chain.sh SMC SOURCE_DIR IDENTIFICATION WORKDIR
set -uo pipefail
smc="$1"; src="$2"; identification="$3"; work="$4"
rm -rf "$work"; mkdir -p "$work/id"
cp "$identification" "$work/id/shoulder.yaml"
sed -e "s|^urdf: .*|urdf: $src/plant/robots/cool3.urdf|" \
  -e "s|^  shoulder: {servo: \(.*\)}$|  shoulder: {servo: \1, identification: id/shoulder.yaml}|" \
  "$src/plant/robots/cool3.yaml" > "$work/robot.yaml"
grep -q 'identification: id/shoulder.yaml' "$work/robot.yaml" || { echo "FAIL: no robot file"; exit 1; }
"$smc" tune --batch "$src/tune/batches/quick.yaml" --robot "$work/robot.yaml" --out "$work/tune" \
  --quiet || { echo "FAIL: tune"; exit 1; }
gains="$work/tune/quick.gains.yaml"
failed=0
fail() { echo "FAIL: $*"; failed=$((failed + 1)); }
for key in robot_hash identification_hash.shoulder identified_read_delay_s; do
  grep -q "^  $key: " "$gains" || fail "the gain file has no provenance.$key"
done
"$smc" gains check "$gains" > /dev/null 2> "$work/err.txt" || fail "the tuned file is refused: $(cat "$work/err.txt")"
[ -s "$work/err.txt" ] && fail "gains check printed to stderr: $(cat "$work/err.txt")"
refused() {  # refused WHAT EXPECTED
  local out; out=$("$smc" gains check "$gains" 2>&1); local rc=$?
  if [ $rc -eq 0 ] || ! grep -qF -- "$2" <<< "$out"; then fail "$1: rc=$rc: $out"; fi
}
cp "$work/id/shoulder.yaml" "$work/shoulder.bak"
echo "# edited" >> "$work/id/shoulder.yaml"
refused "changed identification" "provenance.identification_hash.shoulder: tuned with identification fnv1a64:"
refused "changed identification (file named)" "but $work/id/shoulder.yaml now hashes to"
cp "$work/shoulder.bak" "$work/id/shoulder.yaml"
"$smc" gains check "$gains" > /dev/null 2>&1 || fail "the restored identification is refused"
echo "# edited" >> "$work/robot.yaml"
refused "changed robot file" "provenance.robot_hash: tuned with robot fnv1a64:"
out=$("$smc" gains check "$src/tune/gains/cool3-tdc.gains.yaml" 2>&1 >/dev/null) ||
  fail "a shipped gain file is refused: $out"
grep -qF "has no provenance.robot_hash" <<< "$out" || fail "no note for a file without robot_hash: $out"
[ $failed -eq 0 ] && echo "identified chain: ok"
[ $failed -eq 0 ]
