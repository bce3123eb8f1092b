#!/usr/bin/env bash
# Daemon benchmark: a simulated mission of N dives (default 20) against `bathyplan sim` on
# pseudo-terminals, then the figures the daemon issue names: surfacing → next mission
# accepted (per decision point), CPU per simulated second (≈ CPU share at real time), and
# peak resident memory. Usage: scripts/bench_daemon.sh [DIVES] [SPEEDUP]
set -euo pipefail
cd "$(dirname "$0")/.."
dives=${1:-20}
speedup=${2:-40}
bin=${CARGO_TARGET_DIR:-target}/release/bathyplan
cargo build --release --quiet
tmp=$(mktemp -d)
trap 'kill $sim 2>/dev/null || true; rm -rf "$tmp"' EXIT
cat > "$tmp/c.toml" <<TOML
[mission]
bounds = [0.0, 0.0, 100.0, 50.0]
budget = $dives
initial_dives = 3
[policy]
kind = "replan"
[plan]
dive_length = 80.0
TOML
"$bin" sim --scenario config/scenarios/paper-site.toml --speedup "$speedup" \
    --ports "$tmp/p.toml" --truth "$tmp/truth" > "$tmp/sim.out" 2>/dev/null &
sim=$!
while [ ! -s "$tmp/p.toml" ]; do sleep 0.2; done
/usr/bin/time -f '%M %e %U %S' -o "$tmp/time" "$bin" --config "$tmp/c.toml" run \
    --ports "$tmp/p.toml" --state "$tmp/state" --origin 45.5,-73.6 --exit-when-done
read -r rss wall user sys < "$tmp/time"
python3 - "$tmp/state/mission.json" "$rss" "$wall" "$user" "$sys" "$speedup" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
rss_kb, wall, user, sys_s, speedup = map(float, sys.argv[2:])
lat = m["surfacing_to_accepted_s"]
cpu = user + sys_s
print(f"dives flown: {len(m['dives'])} of {m['budget']} ({m['status']}), {m['plans']} plans, {m['uploads']} uploads")
print(f"surfacing -> next mission accepted: median {sorted(lat)[len(lat)//2]:.2f} s, max {max(lat):.2f} s over {len(lat)} decision points")
print(f"CPU {cpu:.1f} s over {wall:.1f} s wall = {wall*speedup:.0f} s simulated: {100*cpu/(wall*speedup):.2f} % of one core at real time")
print(f"peak resident memory: {rss_kb/1024:.0f} MB")
PY
