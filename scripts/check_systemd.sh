#!/usr/bin/env bash
# Check the shipped unit: `systemd-analyze verify` clean, and the offline security exposure
# rating (printed) at most 1.0. The unit's ExecStart points at the installed binary, which a
# development machine lacks: check a copy that runs this build's binary instead.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${1:-${CARGO_TARGET_DIR:-target}/release/bathyplan}")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed "s|/usr/local/bin/bathyplan|$bin|" systemd/bathyplan.service > "$tmp/bathyplan.service"
systemd-analyze verify "$tmp/bathyplan.service"
line=$(systemd-analyze security --offline=true "$tmp/bathyplan.service" | grep 'Overall exposure level')
echo "$line"
level=$(echo "$line" | sed -E 's/.*: ([0-9.]+) .*/\1/')
awk -v l="$level" 'BEGIN { exit !(l <= 1.0) }' || { echo "exposure $level > 1.0" >&2; exit 1; }
