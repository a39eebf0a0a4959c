#!/usr/bin/env bash
# The console's cost with 1 and with 20 viewers, measured in one run: a real-time station (sim, gateway,
# servo at 20 Hz, monitor) with meridian-web; the console's CPU, the servo's CPU and loop (its stats)
# with no viewer, 1 and 20 (each subscribed to what the page reads); the DDS transport floor of the
# same run. Figures in bench/results/web.json and web.md.
#   bench/web.sh [BUILD_DIR] [SECONDS]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build}
seconds=${2:-30}
bin="$build/bin"
res="$root/bench/results"
mkdir -p "$res"
profiles="$root/deploy/profiles/meridian.xml"
tmp=$(mktemp -d /tmp/meridian-bench-web.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
export NODE_PATH="$build/js/node_modules"

source "$root/bench/common.sh"

sed "s#profiles: \"../profiles/meridian.xml\"#profiles: \"$profiles\"#" "$root/deploy/stations/sim40.pbtxt" > "$tmp/sim40.pbtxt"
lease_domain
dom=$leased
port=$(free_port)
st=(--station "$tmp/sim40.pbtxt" --domain "$dom")
"$bin/meridian-sim" "${st[@]}" --clock real --port "$port" > "$tmp/sim.log" 2>&1 &
sleep 1
"$bin/meridian-gateway" "${st[@]}" --port "$port" > "$tmp/gw.log" 2>&1 &
"$bin/meridian-servo" "${st[@]}" --clock real > "$tmp/servo.log" 2>&1 &
servo=$!
"$bin/meridian-monitor" "${st[@]}" --clock real --database "$tmp/alarms.sqlite" > "$tmp/monitor.log" 2>&1 &
"$bin/meridian-web" "${st[@]}" --port 0 > "$tmp/web.log" 2>&1 &
web=$!
for _ in $(seq 1 100); do grep -q "console at" "$tmp/web.log" && break; sleep 0.2; done
wport=$(grep -o "console at http://127.0.0.1:[0-9]*" "$tmp/web.log" | grep -o "[0-9]*$")
sleep 3
"$bin/meridianctl" "${st[@]}" mode MANUAL_RATE 0.5 -0.5 > /dev/null || true

measure() {  # $1: viewers; prints "web_cpu servo_cpu messages"
  local w0 s0 w1 s1 out
  w0=$(cpu_s "$web"); s0=$(cpu_s "$servo")
  if [[ $1 -gt 0 ]]; then
    out=$(node "$root/tests/js/web_viewers.cjs" "ws://127.0.0.1:$wport/" "$1" "$seconds")
  else
    sleep "$seconds"; out='{"messages":0}'
  fi
  w1=$(cpu_s "$web"); s1=$(cpu_s "$servo")
  python3 -c "import json,sys; o=json.loads('$out'); print(($w1-$w0)/$seconds*100, ($s1-$s0)/$seconds*100, o['messages'])"
}
echo "== the console with 0, 1 and 20 viewers, $seconds s each"
read -r w0 s0 m0 < <(measure 0)
read -r w1 s1 m1 < <(measure 1)
read -r w20 s20 m20 < <(measure 20)
echo "== the transport floor (DDS ping-pong)"
lease_domain
"$bin/dds_pingpong" pong --profiles "$profiles" --domain "$leased" &
pong=$!
floor=$("$bin/dds_pingpong" ping --profiles "$profiles" --domain "$leased" --count 2000 | tail -1 || echo '{}')
kill "$pong"; wait "$pong" 2>/dev/null || true
python3 - "$res" "$seconds" "$w0" "$s0" "$w1" "$s1" "$m1" "$w20" "$s20" "$m20" "$floor" <<'PY'
import json, sys
res, secs = sys.argv[1], float(sys.argv[2])
w0, s0, w1, s1, m1, w20, s20, m20 = map(float, sys.argv[3:11])
try:
    floor = json.loads(sys.argv[11])
except Exception:
    floor = {}
out = {"seconds": secs,
       "viewers": {"0": {"web_cpu_pct": w0, "servo_cpu_pct": s0},
                   "1": {"web_cpu_pct": w1, "servo_cpu_pct": s1, "messages_per_s": m1 / secs},
                   "20": {"web_cpu_pct": w20, "servo_cpu_pct": s20, "messages_per_s": m20 / secs}},
       "transport_floor": floor}
json.dump(out, open(res + "/web.json", "w"), indent=2)
md = ["# The console's cost (bench/web.sh)", "",
      f"A real-time station (sim, gateway, servo, monitor) with meridian-web, {secs:.0f} s per line; each viewer "
      "subscribes to what the page reads.", "",
      "| viewers | meridian-web CPU | servo CPU | messages/s to all viewers |", "| --- | --- | --- | --- |",
      f"| 0 | {w0:.1f} % | {s0:.1f} % | 0 |",
      f"| 1 | {w1:.1f} % | {s1:.1f} % | {m1/secs:.0f} |",
      f"| 20 | {w20:.1f} % | {s20:.1f} % | {m20/secs:.0f} |", "",
      "Transport floor of the same run (DDS ping-pong): " + json.dumps(floor)]
open(res + "/web.md", "w").write("\n".join(md) + "\n")
print("\n".join(md))
PY
