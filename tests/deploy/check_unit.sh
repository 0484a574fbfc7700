#!/usr/bin/env bash
# check_unit.sh GIMBAL: deploy/gimbal.service against systemd's own tools.
#   systemd-analyze verify            the unit parses, its directives and ExecStart exist
#                                     (ExecStart pointed at GIMBAL, the built program)
#   systemd-analyze security --offline=true
#                                     its exposure score: the rating must be SAFE or OK
#                                     (systemd's scale: SAFE, OK, MEDIUM, EXPOSED, UNSAFE)
#                                     and the score at most 2.0 (it is 1.1: a directive
#                                     dropped by mistake shows)
# Exits 77 (ctest: skipped) with a message when systemd-analyze is missing or cannot run
# here (some containers); deploy/install-deps.sh installs the package systemd.
set -uo pipefail
gimbal=$(readlink -f "${1:?usage: check_unit.sh GIMBAL}")
here=$(cd "$(dirname "$0")/../.." && pwd)
unit="$here/deploy/gimbal.service"
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "check_unit: SKIPPED: systemd-analyze is not installed (apt-get install systemd)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed "s#/usr/local/bin/gimbal#$gimbal#" "$unit" > "$tmp/gimbal.service"
if ! out=$(systemd-analyze verify "$tmp/gimbal.service" 2>&1); then
  if printf '%s' "$out" | grep -qiE "no such file or directory.*(bus|/run/systemd)|failed to (connect|initialize)"; then
    echo "check_unit: SKIPPED: systemd-analyze cannot run in this container: $out"
    exit 77
  fi
  echo "check_unit: systemd-analyze verify failed:"
  printf '%s\n' "$out"
  exit 1
fi
[ -z "$out" ] || { echo "check_unit: systemd-analyze verify warned:"; printf '%s\n' "$out"; exit 1; }
echo "check_unit: systemd-analyze verify: ok"
sec=$(systemd-analyze security --offline=true --no-pager "$tmp/gimbal.service" 2>&1) || {
  echo "check_unit: systemd-analyze security --offline=true failed:"
  printf '%s\n' "$sec" | tail -5
  exit 1
}
line=$(printf '%s\n' "$sec" | grep "Overall exposure level")
echo "check_unit: $line"
score=$(printf '%s\n' "$line" | sed -E 's/.*: ([0-9]+\.[0-9]+) ([A-Z]+).*/\1/')
rating=$(printf '%s\n' "$line" | sed -E 's/.*: ([0-9]+\.[0-9]+) ([A-Z]+).*/\2/')
case "$rating" in
  SAFE|OK) ;;
  *) echo "check_unit: rating $rating, want SAFE or OK"; exit 1 ;;
esac
awk -v s="$score" 'BEGIN { exit !(s + 0 <= 2.0) }' || { echo "check_unit: score $score > 2.0"; exit 1; }
echo "check_unit: ok"
