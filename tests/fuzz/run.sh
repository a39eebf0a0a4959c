#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz tree (./meridian fuzz builds it in build-fuzz/) on its committed
# corpus, two at a time, and reports executions, coverage and findings per target: printed, and stored in
# bench/results/fuzz.json and fuzz.md.
#   tests/fuzz/run.sh BUILD_DIR (--seconds N | --runs N) [--max-len BYTES] [TARGET...]
# Each target's new inputs go to BUILD_DIR/fuzz/corpus/<target> (the committed corpus is only read); a
# finding (crash, leak, timeout, out of memory) is written to BUILD_DIR/fuzz/findings/<target>/ and
# makes the run exit 1. A finding is reproduced with `BUILD_DIR/bin/<target> FILE`. Inputs are at most
# --max-len bytes (65536 unless given; a smaller bound keeps a long run fast as its inputs grow).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${1:?usage: tests/fuzz/run.sh BUILD_DIR (--seconds N | --runs N) [TARGET...]}
shift
limit=() what=""
case "${1:-}" in
  --seconds) limit=(-max_total_time="${2:?--seconds N}"); what="$2 s each" ;;
  --runs) limit=(-runs="${2:?--runs N}"); what="$2 executions each" ;;
  *) echo "tests/fuzz/run.sh: give --seconds N or --runs N" >&2; exit 2 ;;
esac
[[ ${2:-} =~ ^[0-9]+$ && ${2} -gt 0 ]] || { echo "tests/fuzz/run.sh: $1 takes a positive whole number, not '${2:-}'" >&2; exit 2; }
shift 2
max_len=65536
if [[ ${1:-} == --max-len ]]; then
  [[ ${2:-} =~ ^[0-9]+$ && ${2} -gt 0 ]] || { echo "tests/fuzz/run.sh: --max-len takes a positive whole number of bytes, not '${2:-}'" >&2; exit 2; }
  max_len=$2
  what="$what, inputs up to $2 bytes"
  shift 2
fi
all=(station_fuzz scenario_fuzz tle_fuzz env_fuzz hardware_fuzz pointing_fuzz command_fuzz mcap_fuzz)
targets=("$@")
((${#targets[@]})) || targets=("${all[@]}")
# Seeds beyond the committed corpus: the files the parsers meet in use.
declare -A extra=(
  [station_fuzz]="$root/deploy/stations"
  [scenario_fuzz]="$root/deploy/scenarios $root/tests/integration/scenarios"
  [tle_fuzz]="$root/deploy/scenarios/data"
)
out="$build/fuzz"
mkdir -p "$out"

run_one() {
  local t=$1 bin="$build/bin/$1"
  [[ -x $bin ]] || { echo "$t: $bin is not built" >&2; return 2; }
  local seeds=()
  [[ -d $root/tests/fuzz/corpus/$t ]] && seeds+=("$root/tests/fuzz/corpus/$t")
  # shellcheck disable=SC2206 # the extra seed folders are a list
  seeds+=(${extra[$t]:-})
  ((${#seeds[@]})) || { echo "$t: no seeds (tests/fuzz/corpus/$t)" >&2; return 2; }
  mkdir -p "$out/corpus/$t" "$out/findings/$t"
  "$bin" "${limit[@]}" -print_final_stats=1 -timeout=20 -rss_limit_mb=2560 -max_len="$max_len" \
    -artifact_prefix="$out/findings/$t/" "$out/corpus/$t" "${seeds[@]}" > "$out/$t.log" 2>&1 || true
}

echo "fuzz: ${targets[*]}; $what; two at a time"
start=$(date +%s)
running=0
for t in "${targets[@]}"; do
  run_one "$t" &
  running=$((running + 1))
  if ((running >= 2)); then
    wait -n || true
    running=$((running - 1))
  fi
done
wait
wall=$(($(date +%s) - start))

python3 - "$out" "$root/bench/results" "$wall" "$what" "${targets[@]}" <<'PY'
import datetime, json, os, re, sys
out, res, wall, what, targets = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5:]
# Each target's newest figures are kept: a run of some targets replaces theirs only.
path = os.path.join(res, "fuzz.json")
try:
    known = json.load(open(path))["targets"]
except (OSError, ValueError, KeyError, TypeError):
    known = {}
if not isinstance(known, dict):
    known = {}
found = 0
today = datetime.date.today().isoformat()
for t in targets:
    log = open(os.path.join(out, t + ".log"), errors="replace").read()
    stat = lambda k: int(m.group(1)) if (m := re.search(r"stat::%s:\s*(\d+)" % k, log)) else None
    cov = re.findall(r"cov: (\d+) ft: (\d+)", log)
    corpus = re.findall(r"corp: (\d+)/", log)
    findings = sorted(os.listdir(os.path.join(out, "findings", t)))
    found += len(findings)
    execs, rate = stat("number_of_executed_units"), stat("average_exec_per_sec")
    # A run of N executions that ended short of them without a finding was stopped (SIGINT): say so.
    asked = re.match(r"(\d+) executions each", what)
    limit = what
    if asked and execs is not None and execs < int(asked.group(1)) and not findings:
        limit = "%s executions asked, stopped at %d" % (asked.group(1), execs)
    known[t] = {"seconds": round(execs / rate) if execs and rate else None, "limit": limit, "date": today, "executions": execs,
                "exec_per_s": stat("average_exec_per_sec"),
                "edges": int(cov[-1][0]) if cov else None, "features": int(cov[-1][1]) if cov else None,
                "corpus": int(corpus[-1]) if corpus else None, "peak_rss_mb": stat("peak_rss_mb"),
                "findings": findings}
os.makedirs(res, exist_ok=True)
json.dump({"targets": known}, open(path, "w"), indent=1, sort_keys=True)
lines = ["# Fuzzing (libFuzzer, clang, ASan and UBSan)", "",
         "`./meridian fuzz --seconds N` or `--runs N` (tests/fuzz/run.sh), two targets at a time on this "
         "machine; each row is that target's newest run.", "",
         "| target | run | date | executions | seconds | exec/s | edges | features | corpus | peak RSS MB | findings |",
         "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
for t in sorted(known):
    r = known[t]
    lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
        t, r["limit"], r["date"], r["executions"], r["seconds"], r["exec_per_s"], r["edges"], r["features"],
        r["corpus"], r["peak_rss_mb"], ", ".join(r["findings"]) or "none"))
# What follows the table in the file (notes on earlier runs, written by hand) stays.
notes = ""
try:
    before = open(os.path.join(res, "fuzz.md")).read().split("\n")
    rows_end = max(i for i, l in enumerate(before) if l.startswith("|")) + 1
    notes = "\n".join(before[rows_end:]).rstrip("\n")
except (OSError, ValueError):
    pass
open(os.path.join(res, "fuzz.md"), "w").write("\n".join(lines) + "\n" + (notes + "\n" if notes.strip() else ""))
print("\n".join(lines[4:]))
print("fuzz: %d s wall" % wall)
if found:
    print("fuzz: %d finding(s) in %s/findings: reproduce with build-fuzz/bin/<target> FILE" % (found, out))
sys.exit(1 if found else 0)
PY
