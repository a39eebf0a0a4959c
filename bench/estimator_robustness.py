#!/usr/bin/env python3
"""The predict-error estimator against the 1972 report's filter when its model or its noise figure is wrong.

Runs the error-budget pass (deploy/scenarios/error_budget_1972.pbtxt) in AUGMENT and AUGMENT_ESTIMATOR,
each with and without receiver noise, once per case:
  nominal        2 mrad noise, the station file says 2
  figure -10 %   the truth's noise 2.2 mrad, the station file says 2 (its figure 10 % low)
  figure +10 %   the truth's noise 1.8 mrad, the station file says 2 (10 % high)
  drift          the time error grows 1 ms per minute from 20 ms at time 0 (the model has a constant)
  4 mrad         4 mrad noise, the station file says 4
  4 mrad, told 2 4 mrad noise, the station file says 2 (its figure half the truth)
and writes bench/results/estimator.{json,md}: tracking error rms and max in segment "track" for each,
the ratio, and what the estimator found against the truth.

  bench/estimator_robustness.py [BUILD_DIR] [--cases nominal,drift,...]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "deploy/scenarios/error_budget_1972.pbtxt")
STATION = os.path.join(ROOT, "deploy/stations/sim40.pbtxt")

CASES = {
    "nominal": {"truth": {}, "station_noise": None, "what": "2 mrad noise, the station file says 2"},
    "figure_low": {"truth": {"receiver_noise_mrad": 2.2}, "station_noise": None,
                   "what": "2.2 mrad noise, the station file says 2 (10 % low)"},
    "figure_high": {"truth": {"receiver_noise_mrad": 1.8}, "station_noise": None,
                    "what": "1.8 mrad noise, the station file says 2 (10 % high)"},
    "drift": {"truth": {"time_error_rate": 1e-3 / 60}, "station_noise": None,
              "what": "time error 20 ms + 1 ms/min (22.5 ms at culmination)"},
    "noise4": {"truth": {}, "station_noise": 4.0, "what": "4 mrad noise, the station file says 4"},
    "noise4_told2": {"truth": {"receiver_noise_mrad": 4.0}, "station_noise": None,
                     "what": "4 mrad noise, the station file says 2"},
}


def variant(case, work):
    """The scenario (and, if the noise figure changes, the station file) for one case."""
    text = open(SCENARIO).read()
    text = text.replace('compare_modes: "AUTOTRACK"\n', "").replace('compare_modes: "PROGRAM"\n', "")
    station = STATION
    if case["station_noise"] is not None:
        st = open(STATION).read()
        st = st.replace('profiles: "../profiles/meridian.xml"',
                        'profiles: "%s"' % os.path.join(ROOT, "deploy/profiles/meridian.xml"))
        st = st.replace("receiver { boresight", "receiver { noise_rms_mrad: %g boresight" % case["station_noise"])
        station = os.path.join(work, "station.pbtxt")
        open(station, "w").write(st)
    text = text.replace('station: "deploy/stations/sim40.pbtxt"', 'station: "%s"' % station)
    extra = "".join(" %s: %.12g" % (k, v) for k, v in case["truth"].items())
    if extra:
        text = text.replace("truth {", "truth {" + extra, 1)
    path = os.path.join(work, "scenario.pbtxt")
    open(path, "w").write(text)
    return path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build", nargs="?", default=os.path.join(ROOT, "build"))
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench/results"))
    a = ap.parse_args()
    binary = os.path.join(a.build, "bin/meridian-scenario")
    rows = []
    for name in a.cases.split(","):
        case = CASES[name]
        work = tempfile.mkdtemp(prefix="meridian-estimator-%s." % name)
        sc = variant(case, work)
        t0 = time.time()
        log = open(os.path.join(work, "run.log"), "w")
        rc = subprocess.call([binary, sc, "--out", os.path.join(work, "out")], stdout=log, stderr=log, cwd=ROOT)
        if rc != 0:
            print("estimator_robustness: case %s failed (rc %d); see %s/run.log" % (name, rc, work), file=sys.stderr)
            return 1
        s = json.load(open(os.path.join(work, "out/summary.json")))
        f, e = s["modes"]["AUGMENT"], s["modes"]["AUGMENT_ESTIMATOR"]
        est = e["estimate"]
        tau_true = 0.02 + case["truth"].get("time_error_rate", 0.0) * 230.0  # at the end of the run
        mu_true = -0.0688 * math.pi / 180 * 1e3
        row = {
            "case": name, "what": case["what"],
            "filter_rms_mrad": f["tracking_error_rms_mrad"], "filter_max_mrad": f["tracking_error_max_mrad"],
            "estimator_rms_mrad": e["tracking_error_rms_mrad"], "estimator_max_mrad": e["tracking_error_max_mrad"],
            "estimator_noise_part_mrad": e["parts"]["receiver_noise_response_rms_mrad"],
            "ratio": f["tracking_error_rms_mrad"] / e["tracking_error_rms_mrad"],
            "time_bias_ms": est["time_bias_s"] * 1e3, "time_bias_sigma_ms": est["time_bias_sigma_s"] * 1e3,
            "time_bias_true_end_ms": tau_true * 1e3,
            "misalignment_mrad": est["misalignment_mrad"], "misalignment_sigma_mrad": est["misalignment_sigma_mrad"],
            "misalignment_true_mrad": [mu_true, 0.0],
            "refused": est["refused"], "refits": est["refits"], "wall_s": round(time.time() - t0, 1),
        }
        rows.append(row)
        print("%-13s filter %.4f  estimator %.4f mrad rms (x%.1f); tau %.2f +- %.2f ms (true %.2f at the end); "
              "mu1 %.4f +- %.4f mrad" % (name, row["filter_rms_mrad"], row["estimator_rms_mrad"], row["ratio"],
                                         row["time_bias_ms"], row["time_bias_sigma_ms"], row["time_bias_true_end_ms"],
                                         est["misalignment_mrad"][0], est["misalignment_sigma_mrad"][0]), flush=True)
    host = subprocess.run(["uname", "-srm"], capture_output=True, text=True).stdout.strip()
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    os.makedirs(a.out, exist_ok=True)
    json.dump({"host": host, "commit": commit, "cases": rows}, open(os.path.join(a.out, "estimator.json"), "w"),
              indent=1)
    with open(os.path.join(a.out, "estimator.md"), "w") as md:
        md.write("# The predict-error estimator against the report's filter, model or noise figure wrong\n\n")
        md.write("`bench/estimator_robustness.py` on %s (commit %s). The error-budget pass, segment `track` "
                 "(100-200 s), tracking error on the sky, mrad; estimates at the end of the run (230 s).\n\n"
                 % (host, commit))
        md.write("| case | AUGMENT rms / max | AUGMENT_ESTIMATOR rms / max | ahead by | time bias found (true) ms "
                 "| misalignment found mrad (true -1.2008) |\n| --- | --- | --- | --- | --- | --- |\n")
        for r in rows:
            md.write("| %s | %.3f / %.3f | %.3f / %.3f | x%.1f | %.2f +- %.2f (%.2f) | %.3f +- %.3f |\n" % (
                r["what"], r["filter_rms_mrad"], r["filter_max_mrad"], r["estimator_rms_mrad"],
                r["estimator_max_mrad"], r["ratio"], r["time_bias_ms"], r["time_bias_sigma_ms"],
                r["time_bias_true_end_ms"], r["misalignment_mrad"][0], r["misalignment_sigma_mrad"][0]))
    print("-> %s/estimator.{json,md}" % a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
