#!/usr/bin/env python3
"""Discovery at scale (issue 16 section 4): N antennas of one station file on one machine and one domain,
each with its own sim, gateway, servo, predict and pointing under one launcher (./meridian up), tracking a
star in real time; once with Fast DDS's multicast discovery and once with two discovery servers (the
primary on host a, 127.0.0.1; the backup on host b, 127.0.0.2, under its own launcher).

  bench/discovery_scale.py BIN_DIR RESULTS_DIR [--counts 1 2 4 8] [--seconds S]

For each: the time from the launchers' start until meridianctl sees every process of every antenna; the
CPU of each antenna's processes and of the discovery servers over S seconds while tracking; the servo
error and late inputs of each antenna; and the UDP traffic on the loopback for 10 s, split by port into
discovery (the domain's metatraffic ports and the servers' ports) and user data.

Writes RESULTS_DIR/discovery_scale.json and RESULTS_DIR/discovery_scale.md.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import loop_levers as ll  # noqa: E402

PROCESSES = ("meridian-sim", "meridian-gateway", "meridian-servo", "meridian-predict", "meridian-pointing")


def station_text(n, ports, servers):
    """sim40's sections, renamed "scale", with N antennas a1..aN each on its own hardware port, and their
    tracking processes placed on host a; with `servers`, the two discovery servers' ports."""
    text = open(ll.STATION).read()
    text = text.replace('name: "sim40"', 'name: "scale"', 1)
    text = re.sub(r'hardware \{ host: "127.0.0.1" port: \d+ \}\n', "", text)
    text = text.replace('profiles: "../profiles/meridian.xml"', f'profiles: "{ll.PROFILES}"')
    if servers:
        text = text.replace("dds { domain: 0 ",
                            f'dds {{ discovery {{ server {{ host: "a" port: {servers[0]} }} '
                            f'server {{ host: "b" port: {servers[1]} }} }} domain: 0 ')
    text += 'host { name: "a" address: "127.0.0.1" }\nhost { name: "b" address: "127.0.0.2" }\n'
    for k in range(n):
        a = f"a{k + 1}"
        text += f'antenna {{ name: "{a}" hardware {{ host: "127.0.0.1" port: {ports[k]} }} }}\n'
        for p in PROCESSES:
            text += f'placement {{ process: "{p}" host: "a" antenna: "{a}" }}\n'
    return text


def pids_of(station):
    """The processes started on `station` by antenna (--antenna NAME), and the discovery servers'."""
    out = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            argv = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
        except OSError:
            continue
        argv = [a.decode(errors="replace") for a in argv if a]
        if station not in argv or not argv:
            continue
        exe = os.path.basename(argv[0])
        if exe == "meridian-discovery":
            out.setdefault("discovery", {})[f"{exe}@{argv[argv.index('--host') + 1]}"] = int(pid)
        elif "--antenna" in argv:
            out.setdefault(argv[argv.index("--antenna") + 1], {})[exe] = int(pid)
    return out


def ctl(bin_dir, domain, station, *args):
    return subprocess.run([os.path.join(bin_dir, "meridianctl"), "--station", station, "--domain", str(domain),
                           "--host", "a", *args], capture_output=True, text=True, timeout=120)


def run_one(bin_dir, work, n, with_servers, seconds):
    mode = "servers" if with_servers else "multicast"
    d = os.path.join(work, f"{mode}-{n}")
    os.makedirs(d)
    domain = ll.lease_domain()
    servers = [ll.free_port(), ll.free_port()] if with_servers else []
    station = os.path.join(d, "scale.pbtxt")
    open(station, "w").write(station_text(n, [ll.free_port() for _ in range(n)], servers))
    procs = ll.Procs(d)
    res = {"mode": mode, "antennas": n}
    try:
        t0 = time.time()
        for host in (["a", "b"] if with_servers else ["a"]):
            procs.start(f"launcher-{host}", [os.path.join(bin_dir, "meridian-launcher"), "--station", station,
                                             "--domain", str(domain), "--host", host, "--log-dir",
                                             os.path.join(d, host), "--run-dir", os.path.join(d, "run")])
        want = {(f"a{k + 1}", p) for k in range(n) for p in PROCESSES}
        seen = set()
        while time.time() - t0 < 180:
            r = ctl(bin_dir, domain, station, "status", "--json", "--wait", "1")
            try:
                seen = {(s["antenna"], s["service"]) for s in json.loads(r.stdout)["services"]}
            except (ValueError, KeyError):
                seen = set()
            if want <= seen:
                break
        res["discovered_s"] = time.time() - t0 if want <= seen else None
        if not want <= seen:
            res["error"] = f"{len(want - seen)} of {len(want)} processes never seen"
            return res
        for k in range(n):
            a = f"a{k + 1}"
            for _ in range(5):
                if ctl(bin_dir, domain, station, "--antenna", a, "target", "--star", ll.STAR, "--from", ll.utc(-10),
                       "--to", ll.utc(7200)).returncode == 0:
                    break
            for _ in range(5):
                if "DONE" in ctl(bin_dir, domain, station, "--antenna", a, "mode", "PROGRAM").stdout:
                    break
        time.sleep(20)  # the slew to the star (at most 18 s) over
        groups = pids_of(station)
        flat = {f"{g}/{exe}": pid for g, m in groups.items() for exe, pid in m.items()}
        w = ll.window(flat, seconds)
        res["cpu_pct_per_antenna"] = {g: sum(w[f"{g}/{e}"]["cpu_pct"] for e in m) for g, m in groups.items()
                                      if g != "discovery"}
        res["cpu_pct_servers"] = sum(w[f"discovery/{e}"]["cpu_pct"] for e in groups.get("discovery", {}))
        res["rss_mb_servers"] = sum(w[f"discovery/{e}"]["rss_kb"] for e in groups.get("discovery", {})) / 1024
        st = json.loads(ctl(bin_dir, domain, station, "status", "--json", "--wait", "2").stdout)
        res["servo"] = {a: {"mode": s["mode"], "error_mrad": max(abs(x["error_rad"]) for x in s["axis"]) * 1e3,
                            "late_inputs": s["late_inputs"]} for a, s in st.get("servos", {}).items()}
        res["traffic"] = ll.capture(domain, 10, d, servers)
    finally:
        procs.stop()
    return res


def markdown(res):
    lines = ["| discovery | antennas | every process seen after (s) | CPU per antenna, mean (% of a core) | "
             "servers' CPU (%) / RSS (MB) | servos in PROGRAM | servo error at the end, worst (mrad) | discovery "
             "traffic (kB/s) | user traffic (kB/s) |", "| --- | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |"]
    for r in res["runs"]:
        if "error" in r:
            lines.append(f"| {r['mode']} | {r['antennas']} | {r['error']} | | | | | | |")
            continue
        cpu = r["cpu_pct_per_antenna"]
        tr = r.get("traffic") or {}  # None without tcpdump
        prog = sum(1 for s in r["servo"].values() if s["mode"] == "MODE_PROGRAM")
        srv = f"{r['cpu_pct_servers']:.1f} / {r['rss_mb_servers']:.0f}" if r["mode"] == "servers" else "—"
        lines.append(f"| {r['mode']} | {r['antennas']} | {r['discovered_s']:.1f} | {sum(cpu.values()) / len(cpu):.1f} | "
                     f"{srv} | {prog} of {len(r['servo'])} | "
                     f"{max(s['error_mrad'] for s in r['servo'].values()):.3f} | "
                     f"{tr.get('discovery_bytes_per_s', float('nan')) / 1e3:.1f} | "
                     f"{tr.get('user_bytes_per_s', float('nan')) / 1e3:.1f} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bin_dir")
    ap.add_argument("results_dir")
    ap.add_argument("--counts", nargs="*", type=int, default=[1, 2, 4, 8])
    ap.add_argument("--seconds", type=float, default=15)
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="meridian-discovery-scale.")
    res = {"machine": " ".join(os.uname()[i] for i in (0, 2, 4)), "cores": os.cpu_count(), "work": work, "runs": []}
    os.makedirs(a.results_dir, exist_ok=True)
    for n in a.counts:
        for with_servers in (False, True):
            r = run_one(a.bin_dir, work, n, with_servers, a.seconds)
            res["runs"].append(r)
            json.dump(res, open(os.path.join(a.results_dir, "discovery_scale.json"), "w"), indent=1)
            open(os.path.join(a.results_dir, "discovery_scale.md"), "w").write(markdown(res))
            print(json.dumps(r), flush=True)
    print(markdown(res))


if __name__ == "__main__":
    main()
