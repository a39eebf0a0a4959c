#!/usr/bin/env bash
# The cost of DDS Security, measured in one run: the real-time loop (sim -> gateway -> servo -> gateway ->
# sim at 20 Hz) with security off and on side by side, then the transport floor (DDS ping-pong), and
# participant start-up with and without security. Figures in bench/results/security.json and security.md.
#   bench/security.sh [BUILD_DIR] [SECONDS]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build}
seconds=${2:-60}
bin="$build/bin"
res="$root/bench/results"
mkdir -p "$res"
profiles="$root/deploy/profiles/meridian.xml"
tmp=$(mktemp -d /tmp/meridian-bench-sec.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT

source "$root/bench/common.sh"

# sim40 twice: as shipped, and with security on (its directory made here).
sed "s#profiles: \"../profiles/meridian.xml\"#profiles: \"$profiles\"#" "$root/deploy/stations/sim40.pbtxt" > "$tmp/plain.pbtxt"
cp "$tmp/plain.pbtxt" "$tmp/secure.pbtxt"
echo "security { dir: \"$tmp/sec\" }" >> "$tmp/secure.pbtxt"
"$bin/meridianctl" --station "$tmp/secure.pbtxt" security init --domains any > /dev/null

# Both loops at once, each on its own domain and port, so that they meet the same machine: run one after
# the other on a shared machine, the p99 of each was set by whatever else ran meanwhile.
start_loop() {  # $1: plain|secure
  lease_domain
  local dom=$leased port
  port=$(free_port)
  eval "dom_$1=$dom"
  "$bin/meridian-sim" --station "$tmp/$1.pbtxt" --domain "$dom" --clock real --port "$port" --stats "$tmp/sim-$1.json" > "$tmp/sim-$1.log" 2>&1 &
  eval "sim_$1=$!"
  sleep 1
  "$bin/meridian-gateway" --station "$tmp/$1.pbtxt" --domain "$dom" --port "$port" > "$tmp/gw-$1.log" 2>&1 &
  eval "gw_$1=$!"
  sleep 1
  "$bin/meridian-servo" --station "$tmp/$1.pbtxt" --domain "$dom" --clock real --stats "$tmp/servo-$1.json" > "$tmp/servo-$1.log" 2>&1 &
  eval "servo_$1=$!"
}

echo "== real time, security off and on side by side, $seconds s"
start_loop plain
start_loop secure
sleep 3
"$bin/meridianctl" --station "$tmp/plain.pbtxt" --domain "$dom_plain" mode MANUAL_RATE 0.5 -0.5 > /dev/null || true
"$bin/meridianctl" --station "$tmp/secure.pbtxt" --domain "$dom_secure" mode MANUAL_RATE 0.5 -0.5 > /dev/null || true
sleep "$seconds"
for m in plain secure; do eval "kill -TERM \$servo_$m \$gw_$m \$sim_$m"; done
wait 2>/dev/null || true
echo "== DDS ping-pong (transport floor, security off)"
lease_domain
"$bin/dds_pingpong" pong --profiles "$profiles" --domain "$leased" &
pong=$!
"$bin/dds_pingpong" ping --profiles "$profiles" --domain "$leased" --count 2000 > "$tmp/pingpong.json"
kill "$pong"; wait "$pong" 2>/dev/null || true
echo "== participant start-up"
lease_domain
"$bin/participant_startup" --profiles "$profiles" --domain "$leased" --count 20 > "$tmp/start-plain.json"
"$bin/participant_startup" --profiles "$profiles" --domain "$leased" --count 20 --security "$tmp/sec" 2>/dev/null | tail -n 1 > "$tmp/start-secure.json"

python3 - "$tmp" "$res" "$(uname -srm)" "$(nproc)" "$seconds" <<'PY'
import json, sys, os
tmp, res, host, ncpu, seconds = sys.argv[1:]
j = lambda n: json.load(open(os.path.join(tmp, n)))
off, on = j("sim-plain.json")["frame_to_drive"], j("sim-secure.json")["frame_to_drive"]
so, ss = j("servo-plain.json")["compute"], j("servo-secure.json")["compute"]
pp = j("pingpong.json")["round_trip"]
sp, sc = j("start-plain.json"), j("start-secure.json")
out = {"machine": host, "cores": int(ncpu), "seconds_each": int(seconds),
       "frame_to_drive_off": off, "frame_to_drive_on": on,
       "servo_compute_off": so, "servo_compute_on": ss,
       "p50_ratio": on["p50_s"] / off["p50_s"], "p99_ratio": on["p99_s"] / off["p99_s"],
       "pingpong_round_trip_off": pp, "startup_off": sp, "startup_on": sc}
json.dump(out, open(os.path.join(res, "security.json"), "w"), indent=1)
ms = lambda s: f"{s*1e3:.3f} ms"
lines = ["# DDS Security: cost", "",
         f"Machine: {host}, {ncpu} cores. Produced by `bench/security.sh`: both loops side by side for {seconds} s, in one run.", "",
         "| figure | p50 | p99 | max | samples |", "| --- | --- | --- | --- | --- |",
         f"| encoder frame out -> drive back, security off | {ms(off['p50_s'])} | {ms(off['p99_s'])} | {ms(off['max_s'])} | {off['count']} |",
         f"| encoder frame out -> drive back, security on | {ms(on['p50_s'])} | {ms(on['p99_s'])} | {ms(on['max_s'])} | {on['count']} |",
         f"| servo iteration, security off | {ms(so['p50_s'])} | {ms(so['p99_s'])} | {ms(so['max_s'])} | {so['count']} |",
         f"| servo iteration, security on | {ms(ss['p50_s'])} | {ms(ss['p99_s'])} | {ms(ss['max_s'])} | {ss['count']} |",
         f"| DDS ping-pong round trip (floor, security off) | {ms(pp['p50_s'])} | {ms(pp['p99_s'])} | {ms(pp['max_s'])} | {pp['count']} |",
         "", f"Ratio on/off: p50 x{out['p50_ratio']:.2f}, p99 x{out['p99_ratio']:.2f} (budget: p99 at most x2).", "",
         "| participant start-up (20 each) | create p50 | create max | two participants matched p50 | max |",
         "| --- | --- | --- | --- | --- |",
         f"| security off | {ms(sp['create_s']['p50'])} | {ms(sp['create_s']['max'])} | {ms(sp['match_s']['p50'])} | {ms(sp['match_s']['max'])} |",
         f"| security on | {ms(sc['create_s']['p50'])} | {ms(sc['create_s']['max'])} | {ms(sc['match_s']['p50'])} | {ms(sc['match_s']['max'])} |"]
open(os.path.join(res, "security.md"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
echo "results in $res/security.json and $res/security.md"
