#!/usr/bin/env bash
# Runs the benchmarks against a built tree and stores their figures in bench/results/.
#   bench/run.sh [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$root/build}
bin="$build/bin"
res="$root/bench/results"
mkdir -p "$res"
profiles="$root/deploy/profiles/meridian.xml"
station="$root/deploy/stations/sim40.pbtxt"
host=$(uname -srm)
ncpu=$(nproc)
tmp=$(mktemp -d /tmp/meridian-bench.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT

# DDS domains from the allocator every test and run uses (libs/launch/lease.hpp): an exclusive lock on
# /tmp/meridian-locks/domain-N, held by an open descriptor of this script until it exits.
lease_domain() {
  local dir=${MERIDIAN_LOCK_DIR:-/tmp/meridian-locks} d fd
  mkdir -p "$dir"
  for d in $(seq 20 220 | shuf); do
    exec {fd}>"$dir/domain-$d"
    if flock -n "$fd"; then
      leased=$d
      return 0
    fi
    exec {fd}>&-
  done
  echo "bench: every DDS domain is held" >&2
  exit 1
}
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

echo "== core costs (Google Benchmark)"
"$bin/core_bench" --benchmark_format=json --benchmark_out="$res/core_bench.json" --benchmark_out_format=json | tail -n 5

echo "== SGP4/SDP4: 2000 element sets x a day at 1 s; one pass table"
"$bin/sgp4_batch" 2000 86400 | tee "$res/sgp4_batch.json"

echo "== loop margins at 20 Hz"
"$bin/loop_margins" 20 | tee "$res/loop_margins_20hz.txt" | tail -n 1

echo "== DDS ping-pong, two processes, control QoS (transport floor)"
lease_domain
"$bin/dds_pingpong" pong --profiles "$profiles" --domain "$leased" &
pong=$!
"$bin/dds_pingpong" ping --profiles "$profiles" --domain "$leased" --count 2000 | tee "$res/dds_pingpong.json"
kill "$pong"; wait "$pong" 2>/dev/null || true

echo "== a reader that joins a writer of the control class after N samples (Fast DDS 2.9.1's history walk)"
lease_domain
"$bin/late_join" --profiles "$profiles" --domain "$leased" --samples 1000,100000,1000000,3000000 | tee "$res/late_join.json"

echo "== real time: sim + gateway + servo at 20 Hz for 110 s (>= 2000 ticks), axes moving"
lease_domain
dom=$leased
port=$(free_port)
"$bin/meridian-sim" --station "$station" --domain "$dom" --clock real --port "$port" --stats "$tmp/sim.json" > "$tmp/sim.log" 2>&1 &
sim=$!
"$bin/meridian-gateway" --station "$station" --domain "$dom" --port "$port" > "$tmp/gw.log" 2>&1 &
gw=$!
"$bin/meridian-servo" --station "$station" --domain "$dom" --clock real --stats "$tmp/servo.json" > "$tmp/servo.log" 2>&1 &
servo=$!
sleep 3
"$bin/meridianctl" --station "$station" --domain "$dom" mode MANUAL_RATE 0.5 -0.5 || true
sleep 107
kill -TERM $servo $gw $sim
wait $servo $gw $sim 2>/dev/null || true
cp "$tmp/sim.json" "$res/realtime_frame_to_drive.json"
cp "$tmp/servo.json" "$res/realtime_servo_loop.json"
cat "$res/realtime_frame_to_drive.json" "$res/realtime_servo_loop.json"

echo "== loop margins at 100 and 200 Hz (the report's figure 3.3b at the faster rates)"
"$bin/loop_margins" 100 > "$res/loop_margins_100hz.txt"
"$bin/loop_margins" 200 > "$res/loop_margins_200hz.txt"
tail -n 1 "$res/loop_margins_100hz.txt" "$res/loop_margins_200hz.txt"

echo "== the loop's levers (scheduling, memory lock, placement, load, rate), the station's footprint, scale"
python3 "$root/bench/loop_levers.py" "$bin" "$res"

echo "== lockstep: sim seconds per wall second"
"$bin/meridian-scenario" "$root/deploy/scenarios/demo.pbtxt" --out "$tmp/demo" | tail -n 1
"$bin/meridian-scenario" "$root/tests/integration/scenarios/step_continuous.pbtxt" --out "$tmp/ct" | tail -n 1
python3 - "$tmp/demo/summary.json" "$tmp/ct/summary.json" > "$res/lockstep_speed.json" <<'PY'
import json, sys
out = {}
for path in sys.argv[1:]:
    s = json.load(open(path))
    out[s["scenario"]] = {"servo_rate_hz": s["servo_rate_hz"], "sim_seconds": s["sim_seconds"], "wall_seconds": s["wall_seconds"],
                          "sim_s_per_wall_s": s["sim_seconds"] / s["wall_seconds"],
                          "ticks_per_wall_s": s["sim_seconds"] * s["servo_rate_hz"] / s["wall_seconds"]}
    # Where a tick's wall time goes: each process's own work per tick (its loop statistics: mean compute
    # per iteration times iterations, over the ticks), the rest being the DDS and TCP hops and the waits
    # between them. The sim's plant integration is timed apart (core_bench BM_SimTick20Hz).
    ticks = s["sim_seconds"] * s["servo_rate_hz"]
    work = {}
    for name, p in s.get("processes", {}).items():
        runs = p.get("loop_stats", [])
        work[name] = sum(r["compute"]["mean_s"] * r["compute"]["count"] for r in runs) / ticks if ticks else 0
    out[s["scenario"]]["tick_wall_s"] = s["wall_seconds"] / ticks
    out[s["scenario"]]["work_per_tick_s"] = work
print(json.dumps(out, indent=1))
PY
cat "$res/lockstep_speed.json"

python3 - "$res" "$host" "$ncpu" > "$res/README.md" <<'PY'
import json, sys, os
res, host, ncpu = sys.argv[1], sys.argv[2], sys.argv[3]
j = lambda n: json.load(open(os.path.join(res, n)))
fd = j("realtime_frame_to_drive.json")["frame_to_drive"]
sv = j("realtime_servo_loop.json")
pp = j("dds_pingpong.json")["round_trip"]
ls = j("lockstep_speed.json")
last_json = lambda n: json.loads(open(os.path.join(res, n)).read().strip().splitlines()[-1])
margins = last_json("loop_margins_20hz.txt")
ms = lambda s: f"{s*1e3:.3f} ms"
print("# Benchmark results\n")
print(f"Machine: {host}, {ncpu} cores. Produced by `./meridian bench` (bench/run.sh).\n")
print("| figure | p50 | p99 | max | samples |\n| --- | --- | --- | --- | --- |")
print(f"| real time, encoder frame leaves the sim -> answering drive back (sim->gateway->DDS->servo->DDS->gateway->sim) | {ms(fd['p50_s'])} | {ms(fd['p99_s'])} | {ms(fd['max_s'])} | {fd['count']} |")
print(f"| DDS ping-pong round trip, two processes, control QoS (floor: the loop has two DDS hops = one round trip) | {ms(pp['p50_s'])} | {ms(pp['p99_s'])} | {ms(pp['max_s'])} | {pp['count']} |")
pj = sv["jitter"]
print(f"| servo iteration interval minus 50 ms (frame-triggered, 1.25-period fallback deadline) | {ms(pj['p50_s'])} | {ms(pj['p99_s'])} | {ms(pj['max_s'])} | {pj['count']} |")
cp = sv["compute"]
print(f"| servo iteration, commands + core + drive write | {ms(cp['p50_s'])} | {ms(cp['p99_s'])} | {ms(cp['max_s'])} | {cp['count']} |")
print(f"\nServo overruns in the real-time run: {sv['overruns']}.\n")
print("| lockstep scenario | servo rate | sim s per wall s | ticks per wall s |\n| --- | --- | --- | --- |")
for k, v in ls.items():
    print(f"| {k} | {v['servo_rate_hz']:.0f} Hz | {v['sim_s_per_wall_s']:.1f} | {v['ticks_per_wall_s']:.0f} |")
cb0 = {b["name"]: b for b in j("core_bench.json")["benchmarks"]}
plant = cb0["BM_SimTick20Hz"]["real_time"] * {"ns": 1e-9, "us": 1e-6, "ms": 1e-3}[cb0["BM_SimTick20Hz"]["time_unit"]]
d = ls["demo"]
print(f"\nWhere a demo tick goes ({d['tick_wall_s']*1e3:.3f} ms of wall time per tick): plant integration {plant*1e3:.3f} ms (core_bench), "
      + ", ".join(f"{k.replace('meridian-', '')} {v*1e3:.3f} ms" for k, v in sorted(d["work_per_tick_s"].items(), key=lambda kv: -kv[1]))
      + f" of each process's own work (loop statistics); the rest, {(d['tick_wall_s'] - plant - sum(d['work_per_tick_s'].values()))*1e3:.3f} ms, "
      "is the hops between them (two TCP, at least two DDS on the loop's path) and the waits for them. The processes work in parallel on "
      "two cores, so the sum is an upper bound of the work on the path.")
print(f"\nLoop margins at 20 Hz (loop_margins_20hz.txt): crossover {margins['crossover_rad_s']:.2f} rad/s, phase margin {margins['phase_margin_rad']:.3f} rad, gain margin {margins['gain_margin_db']:.1f} dB at {margins['phase_crossover_rad_s']:.1f} rad/s, structural peak {margins['structural_peak_25_40_rad_s']:.2f}.")
print("\n| servo rate | crossover (rad/s) | phase margin (deg) | gain margin (dB) | structural peak 25-40 rad/s |\n| --- | --- | --- | --- | --- |")
for hz in (20, 100, 200):
    m = last_json(f"loop_margins_{hz}hz.txt")
    print(f"| {hz} Hz | {m['crossover_rad_s']:.2f} | {m['phase_margin_deg']:.1f} | {m['gain_margin_db']:.1f} | {m['structural_peak_25_40_rad_s']:.2f} |")
print("\n## The loop's levers, the footprint and scale (loop_levers.json, bench/loop_levers.py)\n")
print(open(os.path.join(res, "loop_levers.md")).read())
sg = j("sgp4_batch.json")
print(f"\nSGP4/SDP4 (sgp4_batch.json): {sg['element_sets']} element sets ({sg['deep_space_sets']} deep space) x {sg['seconds_each']} s at 1 s = {sg['propagations']} propagations in {sg['wall_s']:.1f} s on one core: {sg['propagations_per_s']/1e6:.2f} M/s. One {sg['pass_table_rows']}-row pass table (SGP4 + TEME to topocentric): {sg['pass_table_build_ms']:.2f} ms.")
lj = j("late_join.json")["rows"]
print("\n| a control-class reader joins after N samples (late_join.json) | its process heard nothing for | first sample after |\n| --- | --- | --- |")
for r in lj:
    print(f"| {r['samples']} | {r['b_gap_s']:.3f} s | {r['first_a_s']:.3f} s |")
cb = j("core_bench.json")["benchmarks"]
print("\n| periodic path (core_bench.json) | time per call |\n| --- | --- |")
for b in cb:
    print(f"| {b['name']} | {b['real_time']:.0f} {b['time_unit']} |")
PY
echo "results in $res"
