#!/usr/bin/env bash
# `smc report` on the outputs of short stages: every stage found, one <img> per plot written,
# every plot a PNG; bad input refused with the directory or file named and nothing written;
# when Chromium is installed, the page is opened headless with the network off
# (scripts/check-report.sh) and must show every plot.
#   report_cli.sh SMC SOURCE_DIR WORK_DIR
set -euo pipefail
smc="$1"; src="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
xl="$src/datasets/xl330-pendulum/processed"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$smc" identify --quiet --logs "$xl/2026-01-15_10h28m10.json" "$xl/2026-01-15_10h28m42.json" \
  --holdout "$xl/2026-01-15_10h29m14.json" --out "$work/run/identify-xl330" \
  --json "$work/run/identify-xl330.json"
"$smc" tune --quiet --batch "$src/tune/batches/quick.yaml" --out "$work/run/tune" \
  --json "$work/run/tune.json"
"$smc" compare --robot cool3 --duration 2 --controllers kinematic,tdc,abnftsmc \
  --gains "$work/run/tune/quick.gains.yaml" --json "$work/run/compare.json" \
  --out-dir "$work/run/compare" > /dev/null
"$smc" report "$work/run" | tee "$work/report.txt"
page="$work/run/report/index.html"
[ -s "$page" ] || fail "no $page"
for s in identification tuning closed-loop; do
  grep -q "<h2 id=\"$s\"" "$page" || fail "section $s missing"
done
grep -q '<h2 id="deployment"' "$page" && fail "a deployment section without deploy.json"
imgs=$(grep -o '<img src="[^"]*"' "$page" | wc -l)
pngs=$(ls "$work/run/report/"*.png | wc -l)
# 3 fits + convergence + held-out bars + compare bars, tracking, goal, sliding (abnftsmc)
[ "$imgs" -ge 9 ] || fail "only $imgs plots in the page"
[ "$imgs" = "$pngs" ] || fail "$imgs <img> in the page, $pngs PNG files"
grep -q "report: 3 sections, $imgs plots" "$work/report.txt" || fail "summary line"
# the fit table shows the held-out log as such
grep -q '2026-01-15_10h29m14.json</td><td>holdout' "$page" || fail "held-out log not in the table"

# Bad input: an empty directory, a missing one, a malformed summary. Exit 2, named, no page.
mkdir -p "$work/empty"
if "$smc" report "$work/empty" 2> "$work/err.txt"; then fail "an empty directory was accepted"; fi
grep -q "$work/empty: no stage output found" "$work/err.txt" || fail "$(cat "$work/err.txt")"
[ ! -e "$work/empty/report" ] || fail "a report folder was written for an empty directory"
if "$smc" report "$work/missing" 2> "$work/err.txt"; then fail "a missing directory was accepted"; fi
grep -q "$work/missing: not a directory" "$work/err.txt" || fail "$(cat "$work/err.txt")"
mkdir -p "$work/bad"; echo '{"jobs": [' > "$work/bad/tune.json"
set +e; "$smc" report "$work/bad" 2> "$work/err.txt"; rc=$?; set -e
[ "$rc" = 2 ] || fail "malformed tune.json: exit $rc, expected 2"
grep -q "$work/bad/tune.json:2: malformed JSON" "$work/err.txt" || fail "$(cat "$work/err.txt")"
[ -z "$(ls -A "$work/bad" | grep -v tune.json)" ] || fail "something was written for a malformed summary: $(ls -A "$work/bad")"

if command -v chromium > /dev/null; then
  "$src/scripts/check-report.sh" "$work/run/report"
else
  echo "chromium not installed: the headless render check is skipped here (CI runs it)"
fi
echo "report_cli: ok ($imgs plots)"
