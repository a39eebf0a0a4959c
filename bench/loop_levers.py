#!/usr/bin/env python3
"""The control loop's levers, measured (issue 16 section 4), each beside the DDS ping-pong floor taken
under the same conditions in the same run.

  bench/loop_levers.py BIN_DIR RESULTS_DIR [--seconds S] [--only NAME ...] [--skip-station] [--skip-scale]

Loop runs: the sim, the gateway and the servo in real time, the axes moving (MANUAL_RATE), for S seconds
(default 40) in each configuration: normal scheduling or SCHED_FIFO with memory locked (--realtime,
--lock-memory), pinned or not (--cpus), idle or with stress-ng saturating every core at normal priority,
at 20, 100 and 200 Hz. Before each loop run the ping-pong floor is measured under the same scheduling
and the same load. The sim is the hardware's stand-in: it runs with the same levers as the servo, since
real hardware does not share the servo's CPU.

Station run: every station process in real time, idle (STANDBY) and then tracking a star (PROGRAM): CPU
and RSS of each process and of the whole station.

Scale: 1, 2, 4 and 8 antennas in one domain, each with its own sim, gateway, servo, predict and pointing
tracking a star in real time: CPU per antenna, frame-to-drive p99 per antenna, discovery traffic on the
loopback (captured with tcpdump by port: the metatraffic ports of the domain against its user ports).

Writes RESULTS_DIR/loop_levers.json and RESULTS_DIR/loop_levers.md.
"""
import argparse
import datetime
import fcntl
import json
import os
import random
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STATION = os.path.join(ROOT, "deploy", "stations", "sim40.pbtxt")
PROFILES = os.path.join(ROOT, "deploy", "profiles", "meridian.xml")
STAR = "222.67636,74.15550"  # Kochab: circumpolar at the sim40 site
PRIO = 50
CLK_TCK = os.sysconf("SC_CLK_TCK")
PAGE_KB = os.sysconf("SC_PAGE_SIZE") // 1024


def lease_domain():
    """A domain from the allocator every test and run uses (libs/launch/lease.hpp): an exclusive lock on
    /tmp/meridian-locks/domain-N, held by an open descriptor until this process exits."""
    d = os.environ.get("MERIDIAN_LOCK_DIR", "/tmp/meridian-locks")
    os.makedirs(d, exist_ok=True)
    for n in random.sample(range(20, 221), 201):
        f = open(os.path.join(d, f"domain-{n}"), "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            lease_domain.held.append(f)
            return n
        except OSError:
            f.close()
    sys.exit("loop_levers: every DDS domain is held")


lease_domain.held = []


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


class Procs:
    """Processes in their own sessions, stopped (SIGTERM, then SIGKILL) in reverse order."""

    def __init__(self, logdir):
        self.logdir, self.procs = logdir, []

    def start(self, name, argv):
        log = open(os.path.join(self.logdir, name + ".log"), "w")
        p = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        self.procs.append((name, p))
        return p

    def stop(self):
        for _, p in reversed(self.procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        end = time.time() + 10
        for _, p in reversed(self.procs):
            try:
                p.wait(max(0.1, end - time.time()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        self.procs = []


def cpu_s(pid):
    """User + system CPU seconds of every thread of pid so far."""
    with open(f"/proc/{pid}/stat") as f:
        rest = f.read().rsplit(")", 1)[1].split()
    return (int(rest[11]) + int(rest[12])) / CLK_TCK


def rss_kb(pid):
    with open(f"/proc/{pid}/statm") as f:
        return int(f.read().split()[1]) * PAGE_KB


def pss_kb(pid):
    """Proportional set size: each shared page (the libraries every process maps) counted once across the
    processes that share it, so that a sum over the station is the memory the station takes."""
    try:
        with open(f"/proc/{pid}/smaps_rollup") as f:
            for line in f:
                if line.startswith("Pss:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def ctl(bin_dir, domain, station, *args, check=True):
    r = subprocess.run([os.path.join(bin_dir, "meridianctl"), "--station", station, "--domain", str(domain), *args],
                       capture_output=True, text=True, timeout=60)
    if check and (r.returncode != 0 or ("mode" in args[:1] and "DONE" not in r.stdout)):
        raise RuntimeError(f"meridianctl {' '.join(args)}: rc {r.returncode}: {r.stdout[-300:]} {r.stderr[-300:]}")
    return r


def stress(seconds):
    n = os.cpu_count() or 2
    return subprocess.Popen(["stress-ng", "--cpu", str(n), "--cpu-method", "matrixprod", "--timeout", f"{seconds}s",
                             "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


def stop_stress(p):
    if p and p.poll() is None:
        os.killpg(p.pid, signal.SIGTERM)
        p.wait()


def shm_profiles(work):
    """The station's profiles with Fast DDS's shared-memory transport beside UDP (what the station turns off:
    docs/performance.md "Shared memory"), for measuring what it would buy on one host."""
    text = open(PROFILES).read()
    text = text.replace("    </transport_descriptors>",
                        "      <transport_descriptor>\n        <transport_id>meridian_shm</transport_id>\n"
                        "        <type>SHM</type>\n      </transport_descriptor>\n    </transport_descriptors>", 1)
    text = text.replace("<transport_id>meridian_udp</transport_id>\n        </userTransports>",
                        "<transport_id>meridian_shm</transport_id>\n          <transport_id>meridian_udp</transport_id>\n"
                        "        </userTransports>", 1)
    if "meridian_shm</transport_id>\n          <transport_id>meridian_udp" not in text:
        sys.exit("loop_levers: the profiles no longer have the shape the SHM variant edits")
    p = os.path.join(work, "meridian-shm.xml")
    open(p, "w").write(text)
    return p


def pingpong(bin_dir, rt, cpus, interval_ms=1.0, count=2000, profiles=PROFILES):
    """The DDS ping-pong round trip under the loop's scheduling (chrt/taskset as the loop's --realtime and
    --cpus), a round trip every `interval_ms`: 1 ms keeps the CPUs busy; at the loop's own period they go
    idle between round trips as they do in the loop, and waking an idle CPU is part of each hop."""
    domain = lease_domain()
    pre = []
    if rt:
        pre += ["chrt", "-f", str(PRIO)]
    pp = os.path.join(bin_dir, "dds_pingpong")
    pong = subprocess.Popen(pre + (["taskset", "-c", cpus["servo"]] if cpus else []) +
                            [pp, "pong", "--profiles", profiles, "--domain", str(domain)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        out = subprocess.run(pre + (["taskset", "-c", cpus["gateway"]] if cpus else []) +
                             [pp, "ping", "--profiles", profiles, "--domain", str(domain), "--count", str(count),
                              "--interval-ms", str(interval_ms)],
                             capture_output=True, text=True, timeout=300).stdout
    finally:
        os.killpg(pong.pid, signal.SIGTERM)
        pong.wait()
    return json.loads(out[out.index("{"):])["round_trip"]


def loop_run(bin_dir, work, cfg, seconds):
    """One loop configuration: the floor, then sim + gateway + servo for `seconds` with the axes moving."""
    name, rate, rt, cpus, load = cfg["name"], cfg["rate_hz"], cfg["rt"], cfg.get("cpus"), cfg["stress"]
    d = os.path.join(work, name)
    os.makedirs(d)
    st = stress(seconds + 60) if load else None
    try:
        if load:
            time.sleep(1)
        profiles, station = PROFILES, STATION
        if cfg.get("shm"):
            profiles = shm_profiles(d)
            text = open(STATION).read().replace('profiles: "../profiles/meridian.xml"', f'profiles: "{profiles}"')
            station = os.path.join(d, "sim40-shm.pbtxt")
            open(station, "w").write(text)
        floor = pingpong(bin_dir, rt, cpus, profiles=profiles)
        floor_cadence = pingpong(bin_dir, rt, cpus, 1000.0 / rate, int(min(1000, 15 * rate)), profiles)
        domain, port = lease_domain(), free_port()
        procs = Procs(d)
        common = ["--station", station, "--domain", str(domain)]
        lever = lambda who: (["--realtime", str(PRIO), "--lock-memory"] if rt else []) + (
            ["--cpus", cpus[who]] if cpus else [])
        try:
            sim = procs.start("sim", [os.path.join(bin_dir, "meridian-sim"), *common, "--clock", "real", "--port",
                                      str(port), "--rate-hz", str(rate), "--stats", os.path.join(d, "sim.json"),
                                      *lever("sim")])
            gw = procs.start("gateway", [os.path.join(bin_dir, "meridian-gateway"), *common, "--port", str(port),
                                         "--stats", os.path.join(d, "gateway.json"), *lever("gateway")])
            servo = procs.start("servo", [os.path.join(bin_dir, "meridian-servo"), *common, "--clock", "real",
                                          "--rate-hz", str(rate), "--stats", os.path.join(d, "servo.json"),
                                          *lever("servo")])
            time.sleep(3)
            for _ in range(5):
                if ctl(bin_dir, domain, station, "mode", "MANUAL_RATE", "0.5", "-0.5", "--wait", "3",
                       check=False).stdout.find("DONE") >= 0:
                    break
            else:
                raise RuntimeError(f"{name}: the servo never took MANUAL_RATE")
            pids = {"sim": sim.pid, "gateway": gw.pid, "servo": servo.pid}
            c0, t0 = {k: cpu_s(p) for k, p in pids.items()}, time.time()
            time.sleep(seconds)
            cpu = {k: (cpu_s(p) - c0[k]) / (time.time() - t0) * 100 for k, p in pids.items()}
            rss = {k: rss_kb(p) for k, p in pids.items()}
        finally:
            procs.stop()
    finally:
        stop_stress(st)
    sim_s = json.load(open(os.path.join(d, "sim.json")))
    servo_s = json.load(open(os.path.join(d, "servo.json")))
    f2d = sim_s["frame_to_drive"]
    return {"name": name, "rate_hz": rate, "rt": rt, "cpus": cpus, "stress": load, "shm": bool(cfg.get("shm")),
            "seconds": seconds,
            "floor_round_trip": floor, "floor_at_loop_period": floor_cadence, "frame_to_drive": f2d, "servo_jitter": servo_s["jitter"],
            "servo_compute": servo_s["compute"], "servo_overruns": servo_s["overruns"],
            "servo_realtime": servo_s.get("realtime"), "unanswered": sim_s.get("unanswered"),
            "cpu_pct": cpu, "rss_kb": rss,
            "f2d_p99_over_floor_p99": f2d["p99_s"] / floor["p99_s"] if floor["p99_s"] > 0 else None,
            "f2d_p99_over_cadence_floor_p99": f2d["p99_s"] / floor_cadence["p99_s"] if floor_cadence["p99_s"] > 0 else None}


def utc(offset_s):
    return (datetime.datetime.now(datetime.timezone.utc) + datetime.timedelta(seconds=offset_s)).strftime(
        "%Y-%m-%dT%H:%M:%SZ")


def station_file(work, name, port):
    """sim40 renamed (the antenna `name`) on its own hardware port, the profiles path made absolute."""
    text = open(STATION).read()
    text = text.replace('name: "sim40"', f'name: "{name}"', 1)
    text = re.sub(r'hardware \{ host: "127.0.0.1" port: \d+ \}', f'hardware {{ host: "127.0.0.1" port: {port} }}', text)
    text = text.replace('profiles: "../profiles/meridian.xml"', f'profiles: "{PROFILES}"')
    p = os.path.join(work, name + ".pbtxt")
    open(p, "w").write(text)
    return p


def start_antenna(bin_dir, procs, station, domain, port, d, with_rest):
    """One antenna's processes on `station` (the tracking set; with_rest: every station process). Logs are
    named after the station file, so that several antennas share a directory."""
    common = ["--station", station, "--domain", str(domain)]
    b = lambda exe: os.path.join(bin_dir, exe)
    tag = os.path.basename(station)
    start = lambda name, argv: procs.start(f"{tag}-{name}", argv).pid
    pids = {
        "sim": start("sim", [b("meridian-sim"), *common, "--clock", "real", "--port", str(port), "--stats",
                             os.path.join(d, tag + "-sim.json")]),
        "gateway": start("gateway", [b("meridian-gateway"), *common, "--port", str(port)]),
        "servo": start("servo", [b("meridian-servo"), *common, "--clock", "real"]),
        "predict": start("predict", [b("meridian-predict"), *common]),
        "pointing": start("pointing", [b("meridian-pointing"), *common, "--clock", "real"]),
    }
    if with_rest:
        pids["autotrack"] = start("autotrack", [b("meridian-autotrack"), *common, "--clock", "real"])
        pids["augment"] = start("augment", [b("meridian-augment"), *common, "--clock", "real"])
        pids["monitor"] = start("monitor", [b("meridian-monitor"), *common, "--clock", "real", "--database",
                                            os.path.join(d, "alarms.sqlite")])
        pids["recorder"] = start("recorder", [b("meridian-recorder"), *common, "--out", os.path.join(d, "recording")])
        pids["web"] = start("web", [b("meridian-web"), *common, "--port", "0"])
    return pids


def track(bin_dir, domain, station, servo_log):
    """The star as the target, then PROGRAM. With many participants in the domain meridianctl's ack reader
    can match after the servo answered (the ack is volatile), so the servo's own log also counts as the
    answer."""
    for _ in range(5):
        if ctl(bin_dir, domain, station, "target", "--star", STAR, "--from", utc(-10), "--to", utc(7200),
               check=False).returncode == 0:
            break
        time.sleep(1)
    for _ in range(10):
        if "DONE" in ctl(bin_dir, domain, station, "mode", "PROGRAM", "--wait", "8", check=False).stdout:
            return
        if "(PROGRAM) in effect: PROGRAM" in open(servo_log).read():
            return
        time.sleep(1)
    raise RuntimeError(f"{station}: PROGRAM never taken")


def dir_bytes(d):
    return sum(os.path.getsize(os.path.join(d, f)) for f in os.listdir(d)) if os.path.isdir(d) else 0


def window(pids, seconds, recording=None):
    """CPU, RSS and PSS of each process over `seconds`; with `recording` (the recorder's folder) also what
    its files grew by, per minute."""
    c0, t0, b0 = {k: cpu_s(p) for k, p in pids.items()}, time.time(), dir_bytes(recording) if recording else 0
    time.sleep(seconds)
    dt = time.time() - t0
    out = {k: {"cpu_pct": (cpu_s(p) - c0[k]) / dt * 100, "rss_kb": rss_kb(p), "pss_kb": pss_kb(p)}
           for k, p in pids.items()}
    if recording and "recorder" in out:
        out["recorder"]["disk_mib_per_min"] = (dir_bytes(recording) - b0) / 1048576 / dt * 60
    return out


def station_run(bin_dir, work, seconds):
    d = os.path.join(work, "station")
    os.makedirs(d)
    domain, port = lease_domain(), free_port()
    station = station_file(d, "sim40", port)
    procs = Procs(d)
    try:
        pids = start_antenna(bin_dir, procs, station, domain, port, d, True)
        time.sleep(8)
        rec = os.path.join(d, "recording")
        idle = window(pids, seconds, rec)
        track(bin_dir, domain, station, os.path.join(d, os.path.basename(station) + "-servo.log"))
        time.sleep(8)
        tracking = window(pids, seconds, rec)
    finally:
        procs.stop()
    tools = ("recorder", "web")
    total = lambda w, skip=(): {"cpu_pct": sum(v["cpu_pct"] for k, v in w.items() if k not in skip),
                                "rss_mb": sum(v["rss_kb"] for k, v in w.items() if k not in skip) / 1024,
                                "pss_mb": sum(v["pss_kb"] for k, v in w.items() if k not in skip) / 1024}
    return {"seconds": seconds, "idle": idle, "tracking": tracking, "idle_total": total(idle),
            "tracking_total": total(tracking), "idle_services": total(idle, tools),
            "tracking_services": total(tracking, tools)}


def capture(domain, seconds, pcap_dir, meta_ports=()):
    """Loopback UDP bytes for `seconds`, split into the domain's metatraffic (discovery) and user ports by
    the RTPS port formula: 7400 + 250 d + {0 multicast meta, 1 multicast user, 10 + 2 p meta, 11 + 2 p user};
    `meta_ports` (discovery servers' ports) count as metatraffic too."""
    if not shutil.which("tcpdump"):
        return None
    base = 7400 + 250 * domain
    pcap = os.path.join(pcap_dir, f"lo-{domain}.pcap")
    flt = f"udp and (dst portrange {base}-{base + 249}" + "".join(f" or dst port {p}" for p in meta_ports) + ")"
    p = subprocess.Popen(["tcpdump", "-i", "lo", "-n", "-q", "-w", pcap, flt],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(seconds)
    p.send_signal(signal.SIGINT)
    p.wait()
    out = subprocess.run(["tcpdump", "-r", pcap, "-n", "-q"], capture_output=True, text=True).stdout
    meta = user = 0
    for line in out.splitlines():
        m = re.search(r"\.(\d+): UDP, length (\d+)", line)
        if not m:
            continue
        port, n = int(m.group(1)), int(m.group(2))
        off = port - base
        if port in meta_ports or off == 0 or (off >= 10 and off % 2 == 0):
            meta += n
        else:
            user += n
    os.remove(pcap)
    return {"discovery_bytes_per_s": meta / seconds, "user_bytes_per_s": user / seconds}


def scale_run(bin_dir, work, counts, seconds, save, res):
    out = []
    res["scale"] = out
    for n in counts:
        d = os.path.join(work, f"scale-{n}")
        os.makedirs(d)
        domain = lease_domain()
        procs = Procs(d)
        try:
            ants = []
            for k in range(n):
                port = free_port()
                name = f"sim40-{k + 1}"
                station = station_file(d, name, port)
                ants.append((name, station, start_antenna(bin_dir, procs, station, domain, port, d, False)))
            time.sleep(8 + n)
            try:
                for _, station, _ in ants:
                    track(bin_dir, domain, station, os.path.join(d, os.path.basename(station) + "-servo.log"))
            except RuntimeError as e:  # where it stops scaling: recorded, not fatal
                out.append({"antennas": n, "error": str(e)})
                save()
                print(f"scale {n}: {e}", flush=True)
                continue
            time.sleep(8)
            allpids = {f"{a}/{k}": p for a, _, pids in ants for k, p in pids.items()}
            w = window(allpids, seconds)
            traffic = capture(domain, 10, d)
        finally:
            procs.stop()
        per = []
        for name, station, pids in ants:
            f2d = json.load(open(os.path.join(d, os.path.basename(station) + "-sim.json")))["frame_to_drive"]
            per.append({"antenna": name, "cpu_pct": sum(w[f"{name}/{k}"]["cpu_pct"] for k in pids),
                        "rss_mb": sum(w[f"{name}/{k}"]["rss_kb"] for k in pids) / 1024, "frame_to_drive": f2d})
        out.append({"antennas": n, "per_antenna": per, "traffic": traffic,
                    "cpu_pct_total": sum(a["cpu_pct"] for a in per)})
        save()
        print(f"scale {n}: {sum(a['cpu_pct'] for a in per):.1f} % CPU, f2d p99 "
              f"{max(a['frame_to_drive']['p99_s'] for a in per) * 1e3:.2f} ms worst, traffic {traffic}", flush=True)
    return out


CONFIGS = [
    {"name": "20hz-normal", "rate_hz": 20, "rt": False, "stress": False},
    {"name": "20hz-fifo", "rate_hz": 20, "rt": True, "stress": False},
    {"name": "20hz-fifo-pinned", "rate_hz": 20, "rt": True, "stress": False,
     "cpus": {"sim": "0", "gateway": "1", "servo": "1"}},
    {"name": "20hz-fifo-one-cpu", "rate_hz": 20, "rt": True, "stress": False,
     "cpus": {"sim": "1", "gateway": "1", "servo": "1"}},
    {"name": "20hz-fifo-shm", "rate_hz": 20, "rt": True, "stress": False, "shm": True},
    {"name": "20hz-normal-stress", "rate_hz": 20, "rt": False, "stress": True},
    {"name": "20hz-fifo-stress", "rate_hz": 20, "rt": True, "stress": True},
    {"name": "100hz-fifo", "rate_hz": 100, "rt": True, "stress": False},
    {"name": "200hz-fifo", "rate_hz": 200, "rt": True, "stress": False},
    {"name": "200hz-fifo-stress", "rate_hz": 200, "rt": True, "stress": True},
]


def ms(s):
    return f"{s * 1e3:.3f}"


def markdown(res):
    lines = ["| run | rate | scheduling | load | frame-to-drive p50 / p99 / max (ms) | floor every 1 ms p50 / p99 (ms) | "
             "floor every period p50 / p99 (ms) | p99 / floor p99 (1 ms; period) | servo jitter p99 / max (ms) | overruns | "
             "CPU sim / gateway / servo (% of a core) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in res["loop"]:
        f, fl, fc, j = r["frame_to_drive"], r["floor_round_trip"], r["floor_at_loop_period"], r["servo_jitter"]
        sched = ("SCHED_FIFO " + str(PRIO) + ", memory locked" if r["rt"] else "normal") + (
            ", SHM transport" if r.get("shm") else "") + (
            ", pinned " + "/".join(f"{k} {v}" for k, v in r["cpus"].items()) if r["cpus"] else "")
        lines.append(f"| {r['name']} | {r['rate_hz']} Hz | {sched} | {'stress-ng on every core' if r['stress'] else 'idle'} | "
                     f"{ms(f['p50_s'])} / {ms(f['p99_s'])} / {ms(f['max_s'])} | {ms(fl['p50_s'])} / {ms(fl['p99_s'])} | "
                     f"{ms(fc['p50_s'])} / {ms(fc['p99_s'])} | "
                     f"{r['f2d_p99_over_floor_p99']:.2f}; {r['f2d_p99_over_cadence_floor_p99']:.2f} | "
                     f"{ms(j['p99_s'])} / {ms(j['max_s'])} | {r['servo_overruns']} | "
                     f"{r['cpu_pct']['sim']:.1f} / {r['cpu_pct']['gateway']:.1f} / {r['cpu_pct']['servo']:.1f} |")
    if "station" in res:
        s = res["station"]
        lines += ["", "| process | idle CPU % | idle RSS / PSS MB | tracking CPU % | tracking RSS / PSS MB |",
                  "| --- | --- | --- | --- | --- |"]
        for k in s["idle"]:
            i, t = s["idle"][k], s["tracking"][k]
            lines.append(f"| {k} | {i['cpu_pct']:.2f} | {i['rss_kb'] / 1024:.1f} / {i['pss_kb'] / 1024:.1f} | "
                         f"{t['cpu_pct']:.2f} | {t['rss_kb'] / 1024:.1f} / {t['pss_kb'] / 1024:.1f} |")
        for label, i, t in (("**the eight station services**", s["idle_services"], s["tracking_services"]),
                            ("**with the recorder and the web console**", s["idle_total"], s["tracking_total"])):
            lines.append(f"| {label} | {i['cpu_pct']:.2f} | {i['rss_mb']:.1f} / {i['pss_mb']:.1f} | "
                         f"{t['cpu_pct']:.2f} | {t['rss_mb']:.1f} / {t['pss_mb']:.1f} |")
        ri, rt = s["idle"].get("recorder", {}), s["tracking"].get("recorder", {})
        if "disk_mib_per_min" in rt:
            lines += ["", f"Recorder disk (zstd chunks, every topic of the station): {ri['disk_mib_per_min']:.2f} MiB per "
                      f"minute idle, {rt['disk_mib_per_min']:.2f} tracking."]
    if "scale" in res:
        lines += ["", "| antennas | CPU per antenna (% of a core, mean) | CPU total | frame-to-drive p99 per antenna, worst (ms) | "
                  "discovery traffic (kB/s) | user traffic (kB/s) |", "| --- | --- | --- | --- | --- | --- |"]
        for s in res["scale"]:
            if "error" in s:
                lines.append(f"| {s['antennas']} | {s['error']} | | | | |")
                continue
            per = s["per_antenna"]
            tr = s["traffic"] or {}
            lines.append(f"| {s['antennas']} | {s['cpu_pct_total'] / len(per):.1f} | {s['cpu_pct_total']:.1f} | "
                         f"{max(a['frame_to_drive']['p99_s'] for a in per) * 1e3:.2f} | "
                         f"{tr.get('discovery_bytes_per_s', float('nan')) / 1e3:.1f} | {tr.get('user_bytes_per_s', float('nan')) / 1e3:.1f} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bin_dir")
    ap.add_argument("results_dir")
    ap.add_argument("--seconds", type=float, default=40)
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--skip-station", action="store_true")
    ap.add_argument("--skip-scale", action="store_true")
    ap.add_argument("--scale", nargs="*", type=int, default=[1, 2, 4, 8])
    a = ap.parse_args()
    for tool in ("stress-ng", "chrt", "taskset"):
        if not shutil.which(tool):
            sys.exit(f"loop_levers: {tool} is not installed (./meridian bench installs it)")
    work = tempfile.mkdtemp(prefix="meridian-levers.")
    res = {"machine": " ".join(os.uname()[i] for i in (0, 2, 4)), "cores": os.cpu_count(), "work": work, "loop": []}
    os.makedirs(a.results_dir, exist_ok=True)

    def save():
        json.dump(res, open(os.path.join(a.results_dir, "loop_levers.json"), "w"), indent=1)
        open(os.path.join(a.results_dir, "loop_levers.md"), "w").write(markdown(res))

    for cfg in CONFIGS:
        if a.only and cfg["name"] not in a.only:
            continue
        r = loop_run(a.bin_dir, work, cfg, a.seconds)
        res["loop"].append(r)
        save()
        print(f"{r['name']}: frame-to-drive p99 {ms(r['frame_to_drive']['p99_s'])} ms, floor p99 "
              f"{ms(r['floor_round_trip']['p99_s'])} ms, jitter p99 {ms(r['servo_jitter']['p99_s'])} ms, "
              f"overruns {r['servo_overruns']}", flush=True)
    if not a.skip_station:
        res["station"] = station_run(a.bin_dir, work, a.seconds)
        print(f"station: idle {res['station']['idle_total']}, tracking {res['station']['tracking_total']}", flush=True)
        save()
    if not a.skip_scale:
        res["scale"] = scale_run(a.bin_dir, work, a.scale, a.seconds / 2, save, res)
    save()
    print(markdown(res))


if __name__ == "__main__":
    main()
