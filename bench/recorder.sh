#!/usr/bin/env bash
# The cost of recording, measured in one run: the real-time loop (sim -> gateway -> servo -> gateway -> sim
# at 20 Hz) without a recorder and with a meridian-recorder recording every topic, side by side; the
# recorder's CPU and disk per minute, with the chunk compression given (zstd, the default; lz4; none) and
# what the same records take uncompressed; the transport floor (DDS ping-pong). Figures in
# bench/results/recorder.json and recorder.md (recorder-lz4.*, recorder-none.* for the others).
#   bench/recorder.sh [BUILD_DIR] [SECONDS] [COMPRESSION]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build}
seconds=${2:-60}
compression=${3:-zstd}
case $compression in zstd | lz4 | none) ;; *) echo "bench/recorder.sh: COMPRESSION is zstd, lz4 or none, not '$compression'" >&2; exit 2 ;; esac
name=recorder
[[ $compression == zstd ]] || name=recorder-$compression
bin="$build/bin"
res="$root/bench/results"
mkdir -p "$res"
profiles="$root/deploy/profiles/meridian.xml"
tmp=$(mktemp -d /tmp/meridian-bench-rec.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT

source "$root/bench/common.sh"

sed "s#profiles: \"../profiles/meridian.xml\"#profiles: \"$profiles\"#" "$root/deploy/stations/sim40.pbtxt" > "$tmp/sim40.pbtxt"

start_loop() {  # $1: plain|recorded
  lease_domain
  local dom=$leased port
  port=$(free_port)
  eval "dom_$1=$dom"
  if [[ $1 == recorded ]]; then
    "$bin/meridian-recorder" --station "$tmp/sim40.pbtxt" --domain "$dom" --out "$tmp/rec" --compression "$compression" > "$tmp/rec.log" 2>&1 &
    rec=$!
    sleep 1
  fi
  "$bin/meridian-sim" --station "$tmp/sim40.pbtxt" --domain "$dom" --clock real --port "$port" --stats "$tmp/sim-$1.json" > "$tmp/sim-$1.log" 2>&1 &
  eval "sim_$1=$!"
  sleep 1
  "$bin/meridian-gateway" --station "$tmp/sim40.pbtxt" --domain "$dom" --port "$port" > "$tmp/gw-$1.log" 2>&1 &
  eval "gw_$1=$!"
  sleep 1
  "$bin/meridian-servo" --station "$tmp/sim40.pbtxt" --domain "$dom" --clock real --stats "$tmp/servo-$1.json" > "$tmp/servo-$1.log" 2>&1 &
  eval "servo_$1=$!"
}

echo "== real time, without and with a recorder side by side, $seconds s"
start_loop plain
start_loop recorded
sleep 3
"$bin/meridianctl" --station "$tmp/sim40.pbtxt" --domain "$dom_plain" mode MANUAL_RATE 0.5 -0.5 > /dev/null || true
"$bin/meridianctl" --station "$tmp/sim40.pbtxt" --domain "$dom_recorded" mode MANUAL_RATE 0.5 -0.5 > /dev/null || true
cpu0=$(cpu_s "$rec")
t0=$(date +%s.%N)
sleep "$seconds"
cpu1=$(cpu_s "$rec")
t1=$(date +%s.%N)
for m in plain recorded; do eval "kill -TERM \$servo_$m \$gw_$m \$sim_$m"; done
sleep 1
kill -TERM "$rec"
wait 2>/dev/null || true
bytes=$(du -cb "$tmp"/rec/*.mcap | tail -n 1 | cut -f1)
messages=$(grep -o 'stopped: .*' "$tmp/rec.log" | head -n 1)
echo "== DDS ping-pong (transport floor)"
lease_domain
"$bin/dds_pingpong" pong --profiles "$profiles" --domain "$leased" &
pong=$!
"$bin/dds_pingpong" ping --profiles "$profiles" --domain "$leased" --count 2000 > "$tmp/pingpong.json"
kill "$pong"; wait "$pong" 2>/dev/null || true

python3 - "$tmp" "$res" "$(uname -srm)" "$(nproc)" "$seconds" "$cpu0" "$cpu1" "$t0" "$t1" "$bytes" "$messages" "$compression" "$name" <<'PY'
import json, sys, os, re
tmp, res, host, ncpu, seconds, cpu0, cpu1, t0, t1, nbytes, messages, compression, name = sys.argv[1:]
j = lambda n: json.load(open(os.path.join(tmp, n)))
off, on = j("sim-plain.json")["frame_to_drive"], j("sim-recorded.json")["frame_to_drive"]
pp = j("pingpong.json")["round_trip"]
wall = float(t1) - float(t0)
cpu = (float(cpu1) - float(cpu0)) / wall
m = re.search(r"stopped: (\d+) samples recorded, (\d+) missed", messages)
recorded, missed = (int(m.group(1)), int(m.group(2))) if m else (None, None)
v = re.search(r"([0-9.]+) MiB of records in ([0-9.]+) MiB", messages)
records_mib, stored_mib = (float(v.group(1)), float(v.group(2))) if v else (None, None)
ratio = records_mib / stored_mib if v and stored_mib > 0 else None
out = {"machine": host, "cores": int(ncpu), "seconds_each": int(seconds),
       "frame_to_drive_without": off, "frame_to_drive_with": on,
       "p50_ratio": on["p50_s"] / off["p50_s"], "p99_ratio": on["p99_s"] / off["p99_s"],
       "recorder_cpu_fraction": cpu, "recorder_bytes": int(nbytes),
       "recorder_mib_per_minute": int(nbytes) / 1048576 / (wall + 5) * 60,
       "recorded": recorded, "missed": missed, "pingpong_round_trip": pp,
       "compression": compression, "records_mib": records_mib, "chunks_mib": stored_mib, "compression_ratio": ratio}
json.dump(out, open(os.path.join(res, name + ".json"), "w"), indent=1)
ms = lambda s: f"{s*1e3:.3f} ms"
lines = ["# Recording: cost", "",
         f"Machine: {host}, {ncpu} cores. Produced by `bench/recorder.sh BUILD {seconds} {compression}`: both loops side by side for {seconds} s, in one run; the recorder records every topic of its loop (sim, gateway, servo at 20 Hz).", "",
         "| figure | p50 | p99 | max | samples |", "| --- | --- | --- | --- | --- |",
         f"| encoder frame out -> drive back, no recorder | {ms(off['p50_s'])} | {ms(off['p99_s'])} | {ms(off['max_s'])} | {off['count']} |",
         f"| encoder frame out -> drive back, recorded | {ms(on['p50_s'])} | {ms(on['p99_s'])} | {ms(on['max_s'])} | {on['count']} |",
         f"| DDS ping-pong round trip (floor) | {ms(pp['p50_s'])} | {ms(pp['p99_s'])} | {ms(pp['max_s'])} | {pp['count']} |",
         "", f"Ratio recorded/not: p50 x{out['p50_ratio']:.2f}, p99 x{out['p99_ratio']:.2f} (budget: within 10 %).", "",
         f"Recorder: {cpu*100:.1f} % of one core, {out['recorder_mib_per_minute']:.2f} MiB per minute, {recorded} samples recorded, {missed} missed.", "",
         f"Chunks {compression}: {records_mib} MiB of records stored in {stored_mib} MiB" + (f" (records / stored: x{ratio:.1f})." if ratio else ".")]
open(os.path.join(res, name + ".md"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
echo "results in $res/$name.json and $res/$name.md"
