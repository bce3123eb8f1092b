#!/usr/bin/env bash
# Daemon benchmark: a simulated mission of N dives (default 20) against `bathyplan sim` on
# pseudo-terminals, then the figures the daemon issue names: surfacing → next mission
# accepted (per decision point), CPU per simulated second (≈ CPU share at real time), and
# peak resident memory; then the soak: the mission's journal replayed at full speed
# (`bathyplan replay`), its resident memory sampled every 0.2 s (flat over the second half?),
# records dropped and the speed as × real time. Usage: scripts/bench_daemon.sh [DIVES] [SPEEDUP]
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

# Soak: replay the journal at full speed, sampling the resident memory.
"$bin" replay --state "$tmp/state" --out "$tmp/replay" > "$tmp/replay.out" &
rp=$!
: > "$tmp/rss"
while kill -0 "$rp" 2>/dev/null; do
    awk '/VmRSS/ {print $2}' "/proc/$rp/status" >> "$tmp/rss" 2>/dev/null || true
    sleep 0.2
done
wait "$rp"
python3 - "$tmp/replay/replay.json" "$tmp/rss" "$speedup" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
rss = [int(x) / 1024 for x in open(sys.argv[2]).read().split() if x.strip()]
speedup = float(sys.argv[3])
half = rss[len(rss) // 2:] or rss
sim_s = r["mission_s"] * speedup
print(f"soak replay: {r['records']} records, {r['pings']} pings, {r['dropped_bytes']} bytes dropped, "
      f"{r['decisions']} decision points ({r['same_decision']} as live)")
print(f"soak replay: {sim_s:.0f} s simulated in {r['wall_s']:.1f} s = {sim_s / r['wall_s']:.0f}x real time")
print(f"soak replay resident memory: max {max(rss):.0f} MB; second half {min(half):.0f}-{max(half):.0f} MB over {len(rss)} samples")
PY
