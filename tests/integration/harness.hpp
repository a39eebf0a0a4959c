// Shared helpers of the integration tests: run a command, run a scenario, read its CSVs, spawn processes.
#pragma once
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "csv/csv.hpp"
#include "launch/launcher.hpp"
#include "launch/lease.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kDeg = M_PI / 180;
const std::string kBin = MERIDIAN_BIN_DIR;
const std::string kSrc = MERIDIAN_SOURCE_DIR;

struct CmdResult {
  int rc = -1;
  std::string out;
};

inline CmdResult run(const std::string& command) {
  CmdResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline fs::path out_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("meridian-it-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

/// UTC `seconds` from now, ISO 8601 to the second (a real-time station's "now" moves with the clock).
inline std::string utc_of(std::time_t t) {
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}
inline std::string utc_in(double seconds) {
  return utc_of(std::time(nullptr) + static_cast<std::time_t>(seconds));
}

/// Runs a scenario (the runner takes a DDS domain from the allocator) and returns its summary. Without
/// `record`, the run has no recorder (--no-record: the tests that are not about recording save its time).
inline json scenario(const std::string& file, const fs::path& out, int expect_rc = 0, bool record = false) {
  const CmdResult r =
      run(kBin + "/meridian-scenario " + file + " --out " + out.string() + (record ? "" : " --no-record"));
  EXPECT_EQ(r.rc, expect_rc) << r.out;
  std::ifstream in(out / "summary.json");
  if (!in) return json::object();
  return json::parse(in);
}

inline const json* segment(const json& summary, const std::string& label) {
  for (const auto& s : summary["segments"]) {
    if (s["label"] == label) return &s;
  }
  return nullptr;
}

/// A CSV with its header, cells by column name (RFC 4180, as the runner writes it).
using Csv = meridian::csv::Table;

inline Csv read_csv(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return meridian::csv::read_table(in);
}

/// The rows of a CSV file, without its header.
inline std::vector<std::vector<std::string>> csv(const fs::path& file) { return read_csv(file).rows; }

/// A file's whole text ("" when it cannot be read).
inline std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The last `lines` lines of a log, for a failure message: where a process gave up is at its end, and a
/// whole log in a failure is cut in the middle by whoever shows it.
inline std::string log_tail(const fs::path& p, std::size_t lines = 40) {
  const std::string text = read_text(p);
  std::size_t at = text.size(), seen = 0;
  while (at > 0 && seen <= lines)
    if (text[--at] == '\n') ++seen;
  return (at > 0 ? "[... " + p.filename().string() + ", its last " + std::to_string(lines) + " lines]\n"
                 : "") +
         text.substr(at == 0 ? 0 : at + 1);
}

inline std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

/// Waits until `pred` holds, up to `seconds`, looking every 100 ms.
template <class Pred>
bool eventually(double seconds, Pred pred) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return pred();
}

/// Processes of a test station on a domain of its own; every process is stopped when it goes, whatever
/// the test did (an ASSERT between starts leaks nothing).
struct LocalStation {
  meridian::launch::DomainLease lease = meridian::launch::DomainLease::acquire();
  meridian::launch::Launcher procs;
  fs::path dir;
  std::string station;
  explicit LocalStation(const std::string& name,
                        std::string station_file = kSrc + "/deploy/stations/sim40.pbtxt")
      : dir(out_dir(name)), station(std::move(station_file)) {
    fs::create_directories(dir);
  }
  std::string domain() const { return std::to_string(lease.domain()); }
  /// Starts build/bin/<exe> --station S --domain D extra...
  meridian::launch::Process& start(const std::string& exe, std::vector<std::string> extra = {}) {
    meridian::launch::ProcessSpec spec;
    spec.name = exe;
    spec.argv = {kBin + "/" + exe, "--station", station, "--domain", domain()};
    spec.argv.insert(spec.argv.end(), extra.begin(), extra.end());
    spec.log = dir / (exe + ".log");
    return procs.start(spec);
  }
  /// "build/bin/meridianctl --station S --domain D "
  std::string ctl() const {
    return kBin + "/meridianctl --station " + station + " --domain " + domain() + " ";
  }
};

/// A copy of a shipped scenario with the station path (and a data/ TLE) made absolute and lines appended.
inline fs::path variant(const std::string& shipped, const std::string& extra, const fs::path& dir,
                        const std::vector<std::pair<std::string, std::string>>& replace = {}) {
  std::ifstream in(kSrc + "/deploy/scenarios/" + shipped);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  for (const auto& [from, to] : replace) {
    const auto at = text.find(from);
    if (at == std::string::npos) throw std::runtime_error(shipped + ": no '" + from + "' to replace");
    text.replace(at, from.size(), to);
  }
  const std::string key = "station: \"deploy/";
  text.replace(text.find(key), key.size(), "station: \"" + kSrc + "/deploy/");
  const std::string tle = "tle_file: \"data/";
  if (text.find(tle) != std::string::npos)
    text.replace(text.find(tle), tle.size(), "tle_file: \"" + kSrc + "/deploy/scenarios/data/");
  fs::create_directories(dir);
  const fs::path p = dir / shipped;
  std::ofstream(p) << text << extra;
  return p;
}

/// sim40 with security on: its directory made by `meridianctl security init` (every domain, the test's
/// domains coming from the allocator). Returns the station file.
inline fs::path secure_station(const fs::path& dir, const std::string& name = "secure.pbtxt") {
  std::string text = read_text(kSrc + "/deploy/stations/sim40.pbtxt");
  const std::string key = "profiles: \"";
  text.replace(text.find(key), key.size(), key + kSrc + "/deploy/stations/");
  fs::create_directories(dir);
  const fs::path st = dir / name;
  std::ofstream(st) << text << "security { dir: \"" << (dir / "sec").string() << "\" }\n";
  const CmdResult r = run(kBin + "/meridianctl --station " + st.string() + " security init --domains any");
  EXPECT_EQ(r.rc, 0) << r.out;
  return st;
}

/// Two runs of one scenario agree tick by tick in `file` (rows keyed by their first column; a row one
/// recorder missed is skipped, not compared); at least `min_common` ticks are in both.
inline void expect_same_ticks(const fs::path& d1, const fs::path& d2, const std::string& file,
                              std::size_t min_common) {
  std::map<std::string, std::vector<std::string>> a, b;
  for (auto& r : csv(d1 / file)) a[r[0]] = r;
  for (auto& r : csv(d2 / file)) b[r[0]] = r;
  std::size_t common = 0;
  for (const auto& [tick, row] : a) {
    const auto it = b.find(tick);
    if (it == b.end()) continue;
    ++common;
    ASSERT_EQ(row, it->second) << file << " tick " << tick;
  }
  EXPECT_GE(common, min_common) << file;
}

}  // namespace
