// meridian-faults: the fault matrix of docs/reliability.md. A whole station on this machine in real time
// under its supervising launcher (meridian-launcher), tracking a star in PROGRAM (or, --mode, in AUTOTRACK or
// AUGMENT on the sim's receiver signal from that star); each process in turn
// killed (SIGKILL), frozen (SIGSTOP for 0.5 s and for 5 s, then SIGCONT) and restarted cleanly (SIGTERM:
// the launcher starts it again). For each case it measures what the station did, from what the station
// itself published (the sim's truth, the servo's status, the monitor's alarms, the services' states) and
// from the monitor's database:
//  - violations: truth or command samples outside an axis's limits, or a true rate beyond its maximum;
//  - braked_s: from the fault to both brakes applied (the sim's truth), when control was lost;
//  - alarm_s: from the fault to the first alarm raised after it, and whether it names the faulted process;
//  - resumed_s: from the fault to the first of 20 samples in the matrix's mode on the star again (PROGRAM:
//    the servo's error within 0.5 mrad; AUTOTRACK and AUGMENT, which close on the noisy receiver: the
//    sim's true pointing error within half the half-power beamwidth, the star in the receiver's 3 dB
//    beam; a case is interrupted there when the mode is left or the error passes the whole beamwidth,
//    12 dB down), and whether the station got there by itself or an
//    operator's command was needed (what the operator did is listed);
//  - lost: alarm history rows or acknowledgements that were there before the fault and are gone after it,
//    a predict table that had to be asked for again, recordings that shrank or vanished.
// Prints a table and writes OUT/faults.json and OUT/faults.md. Exit 0 when no case moved outside the
// limits, lost data or failed to resume; 1 otherwise; 2 on bad options.
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/types.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "alarm_store.hpp"
#include "config/station.hpp"
#include "launch/launcher.hpp"
#include "launch/lease.hpp"
#include "node/cli.hpp"
#include "time/clock.hpp"
#include "time/tai.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using meridian::time::TaiNs;

namespace {

constexpr double kOnStarMrad = 0.5;  // PROGRAM on Kochab within this, as the deployment tests judge it
constexpr std::size_t kOnStarSamples = 20;
constexpr double kObserveS = 10;  // each case watched at least this long after its fault
// Kochab: never sets at the sim40 site (39 deg N). The predicts' target, and the sim's true one.
constexpr double kStarRaDeg = 222.67636, kStarDecDeg = 74.15550;

TaiNs now() { return meridian::time::RealClock().now(); }
double since_s(TaiNs from, TaiNs to) { return meridian::time::seconds(to - from); }

/// The faults of the matrix, by the name the command line uses.
struct Fault {
  std::string name;
  int signal;        // SIGKILL, SIGSTOP, SIGTERM
  double stopped_s;  // SIGSTOP: how long before SIGCONT
  const char* what;
};
const std::vector<Fault>& faults() {
  static const std::vector<Fault> f = {
      {"kill", SIGKILL, 0, "SIGKILL"},
      {"stop0.5", SIGSTOP, 0.5, "SIGSTOP 0.5 s"},
      {"stop5", SIGSTOP, 5.0, "SIGSTOP 5 s"},
      {"restart", SIGTERM, 0, "clean restart"},
  };
  return f;
}
const Fault* find_fault(const std::string& name) {
  for (const auto& f : faults())
    if (f.name == name) return &f;
  return nullptr;
}

std::string short_name(const std::string& process) {
  return process.rfind("meridian-", 0) == 0 ? process.substr(9) : process;
}

/// The lines a file has gained since the last call (a watcher's log), JSON objects only.
class Tail {
 public:
  explicit Tail(fs::path p) : path_(std::move(p)) {}
  std::vector<json> take() {
    std::vector<json> out;
    std::ifstream in(path_, std::ios::binary);
    if (!in) return out;
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    offset_ += chunk.size();
    partial_ += chunk;
    std::size_t start = 0;
    for (std::size_t nl; (nl = partial_.find('\n', start)) != std::string::npos; start = nl + 1) {
      const std::string line = partial_.substr(start, nl - start);
      if (line.empty() || line[0] != '{') continue;  // the watcher's own log lines
      try {
        out.push_back(json::parse(line));
      } catch (const json::exception&) {
      }
    }
    partial_.erase(0, start);
    return out;
  }

 private:
  fs::path path_;
  std::size_t offset_ = 0;
  std::string partial_;
};

struct Truth {
  TaiNs t;
  double angle[2], rate[2], brake[2];
  double pointing_error;  // rad, NaN when the sim knows no target
};
struct Status {
  TaiNs t;
  std::string mode, cause;
  double command[2], error[2];
  bool limited;
};
struct AlarmSeen {
  TaiNs raised;
  std::string code, text, source;
};

/// Runs a command; its output (stdout and stderr) and exit code.
struct CmdResult {
  int rc = -1;
  std::string out;
};
CmdResult run(const std::string& cmd) {
  CmdResult r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (const std::size_t n = std::fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// The first line of `text` that contains `what` (else its first line), without the newline.
std::string first_line_with(const std::string& text, const std::string& what) {
  std::istringstream in(text);
  std::string line, first;
  while (std::getline(in, line)) {
    if (first.empty()) first = line;
    if (line.find(what) != std::string::npos) return line.substr(0, 200);
  }
  return first.substr(0, 200);
}

/// Pids of the launcher's children on `station` (the launcher and the tool's own watchers aside).
std::map<std::string, pid_t> children_of(const fs::path& station) {
  return meridian::launch::processes_naming(station.string(), {"meridian-launcher", "meridianctl"});
}

struct Options {
  std::string station;  // the station file the matrix's own is made from
  std::string out = "/tmp/meridian-faults";
  std::vector<std::string> processes, fault_names, cases;
  double resume_within_s = 90;
  std::string mode = "PROGRAM";  // PROGRAM, AUTOTRACK or AUGMENT: what the station tracks the star in
};

class Matrix {
 public:
  Matrix(Options o, fs::path bin) : opt_(std::move(o)), bin_(std::move(bin)), lease_(lease()) {}

  int run_all() {
    fs::remove_all(opt_.out);
    fs::create_directories(opt_.out);
    write_station();
    start();
    std::vector<std::pair<std::string, const Fault*>> todo;
    for (const auto& c : opt_.cases) {
      const auto colon = c.find(':');
      todo.push_back({c.substr(0, colon), find_fault(c.substr(colon + 1))});
    }
    for (const auto& p : opt_.processes)
      for (const auto& f : opt_.fault_names) todo.push_back({p, find_fault(f)});
    bool on = operator_until_on_star(120);
    json cases = json::array();
    for (const auto& [process, fault] : todo) {
      if (!on) {
        cases.push_back(
            {{"process", process}, {"fault", fault->name}, {"error", "the station was not on the star"}});
        continue;
      }
      cases.push_back(one_case(process, *fault));
      on = operator_until_on_star(opt_.resume_within_s);
    }
    stop();
    return report(cases);
  }

 private:
  static meridian::launch::DomainLease lease() { return meridian::launch::DomainLease::acquire(); }

  std::string ctl() const {
    return quote((bin_ / "meridianctl").string()) + " --station " + quote(station_.string()) + " --domain " +
           std::to_string(lease_.domain()) + " ";
  }

  /// The station file of the matrix: the given one, one host (this machine's loopback), every process of
  /// the station placed there (those whose binaries are built), its hardware on a free port.
  void write_station() {
    std::ifstream in(opt_.station);
    if (!in) throw std::runtime_error(opt_.station + ": cannot be read");
    if (const auto given = meridian::config::load_station(opt_.station); given.station.antenna_size() > 0)
      throw std::runtime_error(opt_.station + ": a station of several antennas (" +
                               meridian::config::quoted_antenna_names(given.station) +
                               "); the fault matrix runs a station of one antenna (each antenna's processes "
                               "are their own: run it on a file of that antenna's sections)");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const fs::path base = fs::absolute(opt_.station).parent_path();
    const std::string key = "profiles: \"";
    if (const auto at = text.find(key); at != std::string::npos && text.compare(at + key.size(), 1, "/") != 0)
      text.replace(at, key.size(), key + base.string() + "/");
    const auto hw = text.find("hardware {");
    if (hw == std::string::npos) throw std::runtime_error(opt_.station + ": no hardware { } block");
    const auto port_at = text.find("port:", hw);
    const auto port_end = text.find_first_of(" }\n", port_at + 6);
    text.replace(port_at, port_end - port_at, "port: " + std::to_string(meridian::launch::free_tcp_port()));
    text += "\nhost { name: \"local\" address: \"127.0.0.1\" }\n";
    for (const char* p : meridian::config::kStationProcesses) {
      if (!fs::exists(bin_ / p)) continue;
      std::string args;
      const std::string name = p;
      if (name == "meridian-monitor") args = " arg: \"--database\" arg: \"" + database().string() + "\"";
      if (name == "meridian-sim") args = " arg: \"--truth\" arg: \"" + write_truth().string() + "\"";
      if (name == "meridian-recorder")
        args = " arg: \"--out\" arg: \"" + (opt_.out / fs::path("recording")).string() + "\"";
      if (name == "meridian-web") args = " arg: \"--port\" arg: \"0\"";
      text += "placement { process: \"" + name + "\" host: \"local\"" + args + " }\n";
      placed_.push_back(name);
    }
    station_ = fs::path(opt_.out) / "station.pbtxt";
    std::ofstream(station_) << text;
    file_ = meridian::config::load_station(station_.string());
    antenna_ = file_.station.name();
    beam_rad_ = meridian::config::beamwidth_rad(file_.station.receiver());
  }
  fs::path database() const { return fs::path(opt_.out) / "alarms.sqlite"; }
  /// The sim's true target: the star the predicts are asked for, so that its receiver has the star's signal
  /// (AUTOTRACK and AUGMENT close on it) and its truth says how far the RF axis is from the star.
  fs::path write_truth() const {
    const fs::path p = fs::path(opt_.out) / "truth.pbtxt";
    std::ofstream(p) << "target { name: \"Kochab\" ra_deg: " << std::to_string(kStarRaDeg)
                     << " dec_deg: " << std::to_string(kStarDecDeg) << " }\nepoch_utc: \""
                     << meridian::time::iso_utc(now()) << "\"\n";
    return p;
  }

  void start() {
    const fs::path dir = opt_.out;
    meridian::launch::ProcessSpec spec;
    spec.name = "meridian-launcher";
    spec.argv = {(bin_ / "meridian-launcher").string(),
                 "--station",
                 station_.string(),
                 "--domain",
                 std::to_string(lease_.domain()),
                 "--log-dir",
                 (dir / "logs").string(),
                 "--run-dir",
                 (dir / "run").string()};
    spec.log = dir / "launcher.log";
    procs_.start(spec);
    fs::create_directories(dir / "watch");
    for (const char* topic :
         {"meridian/sim/truth", "meridian/servo/status", "meridian/monitor/alarm", "meridian/system/state"}) {
      meridian::launch::ProcessSpec w;
      w.name = std::string("watch ") + topic;
      std::string file = topic;
      for (auto& c : file) c = c == '/' ? '_' : c;
      w.log = dir / "watch" / (file + ".jsonl");
      w.argv = {(bin_ / "meridianctl").string(),
                "--station",
                station_.string(),
                "--domain",
                std::to_string(lease_.domain()),
                "echo",
                topic,
                "--json",
                "--count",
                "0"};
      procs_.start(w);
      tails_.emplace(topic, Tail(w.log));
    }
  }
  void stop() { procs_.stop_all(std::chrono::milliseconds(8000)); }

  /// Reads what the watchers have written since the last call.
  void poll() {
    for (const auto& j : tails_.at("meridian/sim/truth").take()) {
      Truth t{j.value("tai_ns", TaiNs{0}),
              {},
              {},
              {},
              j.value("target_valid", false) ? j.value("pointing_error_rad", NAN) : NAN};
      for (int i = 0; i < 2; ++i) {
        t.angle[i] = j["axis"][i].value("angle_rad", NAN);
        t.rate[i] = j["axis"][i].value("rate_rad_s", NAN);
        t.brake[i] = j["axis"][i].value("brake_level", NAN);
      }
      truth_.push_back(t);
    }
    for (const auto& j : tails_.at("meridian/servo/status").take()) {
      Status s{j.value("tai_ns", TaiNs{0}), j.value("mode", ""), j.value("cause", ""), {}, {}, false};
      for (int i = 0; i < 2; ++i) {
        s.command[i] = j["axis"][i].value("command_rad", NAN);
        s.error[i] = j["axis"][i].value("error_rad", NAN);
        s.limited = s.limited || j["axis"][i].value("limited", false);
      }
      status_.push_back(s);
    }
    for (const auto& j : tails_.at("meridian/monitor/alarm").take()) {
      const TaiNs raised = j.value("raised_tai_ns", TaiNs{0});
      const std::string code = j.value("code", "");
      if (raised != 0 && raised_.insert({code, raised}).second)
        alarms_.push_back({raised, code, j.value("text", ""), j.value("source", "")});
    }
    for (const auto& j : tails_.at("meridian/system/state").take())
      if (j.value("antenna", "") == antenna_) state_[j.value("service", "")] = j;
  }

  std::string mode_id() const { return "MODE_" + opt_.mode; }
  bool program() const { return opt_.mode == "PROGRAM"; }

  /// A status sample in the matrix's mode as commanded or entered again by the servo itself (not holding
  /// or coasting on a stale input), no limit acting; in PROGRAM within kOnStarMrad of its command.
  bool tracking(const Status& s) const {
    if (s.mode != mode_id() || s.limited) return false;
    if (s.cause != "CAUSE_COMMANDED" && s.cause != "CAUSE_AUTOTRACK_RESUMED" &&
        s.cause != "CAUSE_AUGMENT_RESUMED" && s.cause != "CAUSE_POINTING_BACK_RESUMED")
      return false;
    return !program() || std::hypot(s.error[0], s.error[1]) * 1e3 < kOnStarMrad;
  }
  /// AUTOTRACK and AUGMENT: every truth sample stamped from `from` to `to` (at least one) has the RF axis
  /// within `beams` half-power beamwidths of the star (sim40's: 12.9 mrad). Their servo error is the
  /// receiver's (2 mrad rms of noise on sim40), so it says little; AUTOTRACK's true error is about 2 mrad
  /// rms by design (the 1972 report's budget), up to 6 mrad at times. On the star again takes half a
  /// beamwidth; an interruption, the whole (hysteresis, so that the noise alone does not interrupt a
  /// case). PROGRAM is judged by the servo's error alone.
  bool truth_on_star(TaiNs from, TaiNs to, double beams) const {
    if (program()) return true;
    std::size_t n = 0;
    for (std::size_t k = truth_.size(); k-- > 0 && truth_[k].t >= from;) {
      if (truth_[k].t > to) continue;
      if (!(truth_[k].pointing_error < beams * beam_rad_)) return false;
      ++n;
    }
    return n > 0;
  }

  /// The start of the newest run of kOnStarSamples status samples tracking, all stamped after `after` and
  /// the newest less than a second old, with the truth on the star over them; 0 when there is none.
  TaiNs on_star_since(TaiNs after) const {
    if (status_.size() < kOnStarSamples) return 0;
    if (since_s(status_.back().t, now()) > 1.0) return 0;
    const TaiNs first = status_[status_.size() - kOnStarSamples].t;
    for (std::size_t k = status_.size() - kOnStarSamples; k < status_.size(); ++k)
      if (status_[k].t <= after || !tracking(status_[k])) return 0;
    return truth_on_star(first, status_.back().t, 0.5) ? first : 0;
  }

  /// Steps an operator would take to have the station on the star again. Returns what it did ("" when
  /// nothing was needed yet).
  std::string operator_step() {
    const std::string mode = status_.empty() ? "" : status_.back().mode;
    if (!program() && mode == "MODE_PROGRAM") {
      // On the star's predicts: the matrix's mode once PROGRAM has it there (within kOnStarMrad).
      const auto& s = status_.back();
      if (!(std::hypot(s.error[0], s.error[1]) * 1e3 < kOnStarMrad)) return "";
      const CmdResult m = run(ctl() + "mode " + opt_.mode);
      return m.out.find("DONE") != std::string::npos
                 ? "mode " + opt_.mode
                 : "mode " + opt_.mode + " refused: " + first_line_with(m.out, "REJECTED");
    }
    std::string did;
    if (mode == "MODE_FAULT") {
      run(ctl() + "reset");
      did = "reset; ";
    }
    CmdResult m = run(ctl() + "mode PROGRAM");
    if (m.out.find("DONE") != std::string::npos) return did + "mode PROGRAM";
    // Refused for another reason than a missing pointing command (a FAULT whose cause lasts, an encoder
    // not yet good): asked again later.
    if (m.out.find("pointing command") == std::string::npos)
      return did + "mode PROGRAM refused: " + first_line_with(m.out, "REJECTED");
    // No table to follow (the first start, or a predict table lost): the target asked for again.
    const std::string from = meridian::time::iso_utc(now() - meridian::time::nanoseconds(10.0));
    const std::string to = meridian::time::iso_utc(now() + meridian::time::nanoseconds(7200.0));
    const CmdResult t = run(ctl() + "target --star " + std::to_string(kStarRaDeg) + "," +
                            std::to_string(kStarDecDeg) + " --from " + from + " --to " + to);
    if (t.rc != 0) return did + "target refused: " + t.out.substr(0, 200);
    target_sent_ = true;
    m = run(ctl() + "mode PROGRAM");
    return did + "target; mode PROGRAM" + (m.out.find("DONE") != std::string::npos ? "" : " (not done)");
  }

  /// Waits until the station is on the star, acting as an operator when the servo is not in PROGRAM for
  /// 2 s while every placed process runs. True when on the star within `within_s`.
  bool operator_until_on_star(double within_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(within_s);
    auto last_try = std::chrono::steady_clock::now() - std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < until) {
      poll();
      if (on_star_since(0) != 0) return true;
      const bool all_up = children_of(station_).size() == placed_.size();
      const bool off = status_.empty() || status_.back().mode != mode_id();
      if (all_up && off && std::chrono::steady_clock::now() - last_try > std::chrono::seconds(3)) {
        last_try = std::chrono::steady_clock::now();
        if (const std::string did = operator_step(); !did.empty()) spdlog::info("operator: {}", did);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return false;
  }

  std::map<std::string, meridian::monitor::Record> records() const {
    std::map<std::string, meridian::monitor::Record> out;
    try {
      const meridian::monitor::AlarmStore store(database().string(), true);
      for (auto& r : store.load(antenna_)) out[r.code] = r;
    } catch (const std::exception& e) {
      spdlog::warn("{}", e.what());
    }
    return out;
  }
  std::set<std::tuple<TaiNs, std::string, std::string>> history() const {
    std::set<std::tuple<TaiNs, std::string, std::string>> out;
    try {
      const meridian::monitor::AlarmStore store(database().string(), true);
      for (const auto& r : store.history(antenna_, 10000000))
        out.insert({r.event.t, r.event.code, r.event.kind});
    } catch (const std::exception& e) {
      spdlog::warn("{}", e.what());
    }
    return out;
  }
  std::map<std::string, std::uintmax_t> recordings() const {
    std::map<std::string, std::uintmax_t> out;
    const fs::path dir = fs::path(opt_.out) / "recording";
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(dir, ec))
      if (e.path().extension() == ".mcap") out[e.path().string()] = fs::file_size(e.path(), ec);
    return out;
  }

  /// The operator acknowledges every alarm that waits for it (so that the next case shows whether an
  /// acknowledgement survives).
  void acknowledge_all() {
    for (const auto& [code, r] : records())
      if (r.phase != meridian::monitor::Phase::kNormal && r.acknowledged_by.empty())
        run(ctl() + "ack " + quote(code) + " --user faults");
  }

  json one_case(const std::string& process, const Fault& fault) {
    json c = {{"process", process}, {"fault", fault.name}, {"what", fault.what}};
    spdlog::info("case {} {}", process, fault.what);
    acknowledge_all();
    std::this_thread::sleep_for(std::chrono::seconds(1));
    const auto records_before = records();
    const auto history_before = history();
    const auto recordings_before = recordings();
    target_sent_ = false;
    const auto pids = children_of(station_);
    if (!pids.count(process)) {
      c["error"] = process + " is not running";
      return c;
    }
    const pid_t pid = pids.at(process);
    poll();
    const std::size_t truth_from = truth_.size(), status_from = status_.size(), alarms_from = alarms_.size();
    const TaiNs t0 = now();
    ::kill(pid, fault.signal);
    if (fault.signal == SIGSTOP) {
      std::this_thread::sleep_for(std::chrono::duration<double>(fault.stopped_s));
      ::kill(pid, SIGCONT);
    }
    const TaiNs t_back = now();
    // Recovery: by itself, or with an operator who steps in once the process is back and the servo has
    // been out of PROGRAM for 3 s.
    std::vector<std::string> operator_did;
    TaiNs resumed = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(opt_.resume_within_s);
    auto off_since = std::chrono::steady_clock::time_point{};
    while (std::chrono::steady_clock::now() < until) {
      poll();
      if (const TaiNs s = on_star_since(t_back); s != 0) {
        resumed = s;
        break;
      }
      const auto kids = children_of(station_);
      const bool back = kids.size() == placed_.size() &&
                        (fault.signal == SIGSTOP || (kids.count(process) && kids.at(process) != pid));
      const bool off = status_.size() == status_from || status_.back().mode != mode_id();
      if (!back || !off) {
        off_since = {};
      } else if (off_since == std::chrono::steady_clock::time_point{}) {
        off_since = std::chrono::steady_clock::now();
      } else if (std::chrono::steady_clock::now() - off_since > std::chrono::seconds(3)) {
        if (std::string did = operator_step(); !did.empty()) operator_did.push_back(std::move(did));
        off_since = {};
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // Alarms of the case still on their way: watched until kObserveS after the fault at least.
    while (since_s(t0, now()) < kObserveS) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    poll();
    // Limits: every true angle and rate, every commanded angle of the case.
    int violations = 0;
    std::string first_violation;
    const auto note = [&](TaiNs t, const std::string& what) {
      if (violations++ == 0) first_violation = meridian::time::iso_utc(t) + " " + what;
    };
    for (int i = 0; i < 2; ++i) {
      const auto lim = meridian::config::axis_limits_rad(file_.station, i);
      for (std::size_t k = truth_from; k < truth_.size(); ++k) {
        const auto& t = truth_[k];
        if (!(t.angle[i] >= lim.min_rad - 1e-3 && t.angle[i] <= lim.max_rad + 1e-3))
          note(t.t, "axis " + std::to_string(i + 1) + " at " + std::to_string(t.angle[i]) + " rad");
        if (!(std::abs(t.rate[i]) <= 1.1 * lim.max_rate_rad_s))
          note(t.t, "axis " + std::to_string(i + 1) + " rate " + std::to_string(t.rate[i]) + " rad/s");
      }
      for (std::size_t k = status_from; k < status_.size(); ++k) {
        const auto& s = status_[k];
        if (std::isfinite(s.command[i]) &&
            (s.command[i] < lim.min_rad - 1e-6 || s.command[i] > lim.max_rad + 1e-6))
          note(s.t,
               "axis " + std::to_string(i + 1) + " commanded to " + std::to_string(s.command[i]) + " rad");
      }
    }
    c["violations"] = violations;
    if (violations) c["first_violation"] = first_violation;
    // Brakes: both applied (the truth's brake level) after the fault.
    for (std::size_t k = truth_from; k < truth_.size(); ++k)
      if (truth_[k].t > t0 && truth_[k].brake[0] > 0.9 && truth_[k].brake[1] > 0.9) {
        c["braked_s"] = since_s(t0, truth_[k].t);
        break;
      }
    for (std::size_t k = status_from; k < status_.size(); ++k)
      if (status_[k].t > t0 && status_[k].mode != mode_id()) {
        c["left_mode_s"] = since_s(t0, status_[k].t);
        c["left_mode_for"] = status_[k].mode + " " + status_[k].cause;
        break;
      }
    // Alarms raised after the fault; the first, and the first naming the process.
    json raised = json::array();
    for (std::size_t k = alarms_from; k < alarms_.size(); ++k) {
      const auto& a = alarms_[k];
      if (a.raised < t0) continue;
      raised.push_back(a.code);
      const std::string sn = short_name(process);
      const bool names =
          a.code.find("." + sn + ".") != std::string::npos || a.text.find(process) != std::string::npos ||
          ((process == "meridian-sim" || process == "meridian-gateway") && a.code == "link.down");
      if (!c.contains("alarm_s")) {
        c["alarm_s"] = since_s(t0, a.raised);
        c["alarm"] = a.code;
      }
      if (names && !c.contains("naming_alarm_s")) {
        c["naming_alarm_s"] = since_s(t0, a.raised);
        c["naming_alarm"] = a.code;
      }
    }
    c["alarms"] = raised;
    if (resumed != 0) {
      // Uninterrupted: every status sample of the case tracking in the matrix's mode, none missing, and
      // the truth on the star throughout.
      bool interrupted = status_.size() == status_from;
      for (std::size_t k = status_from; k < status_.size() && !interrupted; ++k)
        interrupted =
            !tracking(status_[k]) || (k > status_from && since_s(status_[k - 1].t, status_[k].t) > 0.3);
      interrupted = interrupted || !truth_on_star(status_[status_from].t, status_.back().t, 1.0);
      c["resumed_s"] = interrupted ? since_s(t0, resumed) : 0.0;
      c["interrupted"] = interrupted;
    }
    c["resumed_by"] = resumed == 0
                          ? "not within " + std::to_string(static_cast<int>(opt_.resume_within_s)) + " s"
                      : operator_did.empty() ? "itself"
                                             : "operator";
    c["operator"] = operator_did;
    // Data: history rows and acknowledgements from before the fault, the predict table, recordings.
    const auto history_after = history();
    int rows_lost = 0;
    for (const auto& h : history_before) rows_lost += history_after.count(h) ? 0 : 1;
    int acks_lost = 0;
    const auto records_after = records();
    for (const auto& [code, r] : records_before) {
      if (r.acknowledged_by.empty()) continue;
      const auto it = records_after.find(code);
      if (it == records_after.end() ||
          (it->second.acknowledged_by.empty() && it->second.raised <= r.acknowledged))
        ++acks_lost;
    }
    int recordings_lost = 0;
    const auto recordings_after = recordings();
    for (const auto& [path, size] : recordings_before) {
      const auto it = recordings_after.find(path);
      if (it == recordings_after.end() || it->second < size) ++recordings_lost;
    }
    c["lost"] = {{"history_rows", rows_lost},
                 {"acknowledgements", acks_lost},
                 {"predict_table", target_sent_},
                 {"recordings", recordings_lost}};
    c["history_rows"] = history_after.size();
    c["recording_files"] = recordings_after.size();
    c["ok"] = violations == 0 && resumed != 0 && rows_lost == 0 && acks_lost == 0 && !target_sent_ &&
              recordings_lost == 0;
    spdlog::info("case {} {}: {}", process, fault.what, c.dump());
    return c;
  }

  static std::string cell(const json& c, const char* key, const char* unit = " s") {
    if (!c.contains(key)) return "—";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f%s", c[key].get<double>(), unit);
    return buf;
  }

  int report(const json& cases) const {
    std::ofstream(fs::path(opt_.out) / "faults.json")
        << json{{"station", station_.string()}, {"mode", opt_.mode}, {"cases", cases}}.dump(1) << "\n";
    std::ostringstream md;
    md << "| process | fault | outside limits | braked | left " << opt_.mode
       << " | first alarm | alarm naming it | on the star again | by | data lost |\n";
    md << "| --- | --- | ---: | ---: | ---: | --- | --- | ---: | --- | --- |\n";
    bool ok = true;
    for (const auto& c : cases) {
      if (c.contains("error")) {
        md << "| " << c["process"].get<std::string>() << " | " << c["fault"].get<std::string>() << " | "
           << c["error"].get<std::string>() << " |||||||\n";
        ok = false;
        continue;
      }
      ok = ok && c["ok"].get<bool>();
      std::string lost;
      for (const auto& [k, v] : c["lost"].items())
        if ((v.is_boolean() && v.get<bool>()) || (v.is_number() && v.get<int>() > 0))
          lost += (lost.empty() ? "" : ", ") + k + (v.is_number() ? " " + std::to_string(v.get<int>()) : "");
      const std::string resumed = !c.contains("resumed_s")        ? "no"
                                  : !c["interrupted"].get<bool>() ? "not interrupted"
                                                                  : cell(c, "resumed_s");
      md << "| " << c["process"].get<std::string>() << " | " << c["what"].get<std::string>() << " | "
         << c["violations"].get<int>() << " | " << cell(c, "braked_s") << " | " << cell(c, "left_mode_s")
         << " | " << (c.contains("alarm") ? c["alarm"].get<std::string>() + " " + cell(c, "alarm_s") : "—")
         << " | "
         << (c.contains("naming_alarm")
                 ? c["naming_alarm"].get<std::string>() + " " + cell(c, "naming_alarm_s")
                 : "—")
         << " | " << resumed << " | " << c["resumed_by"].get<std::string>();
      for (const auto& d : c["operator"]) md << "; " << d.get<std::string>();
      md << " | " << (lost.empty() ? "none" : lost) << " |\n";
    }
    std::ofstream(fs::path(opt_.out) / "faults.md") << md.str();
    std::cout << md.str() << std::flush;
    return ok ? 0 : 1;
  }

  Options opt_;
  fs::path bin_;
  meridian::launch::DomainLease lease_;
  fs::path station_;
  meridian::config::StationFile file_;
  std::string antenna_;
  double beam_rad_ = 0;  // the receiver's half-power beamwidth
  std::vector<std::string> placed_;
  meridian::launch::Launcher procs_;
  std::map<std::string, Tail> tails_;
  std::vector<Truth> truth_;
  std::vector<Status> status_;
  std::vector<AlarmSeen> alarms_;
  std::set<std::pair<std::string, TaiNs>> raised_;
  std::map<std::string, json> state_;
  bool target_sent_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "meridian-faults: the fault matrix (docs/reliability.md): each process of a real-time station "
      "killed, frozen and restarted mid-track under its launcher, and what the station did"};
  Options opt;
  app.add_option("--station", opt.station, "the station file the matrix's station is made from")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", opt.out, "where the station's logs, watch files and faults.{json,md} go");
  app.add_option("--process", opt.processes, "a process of the matrix (default: every placed process)");
  app.add_option("--fault", opt.fault_names, "kill, stop0.5, stop5 or restart (default: all four)")
      ->check(CLI::IsMember({"kill", "stop0.5", "stop5", "restart"}));
  app.add_option("--case", opt.cases, "PROCESS:FAULT, one case (instead of --process x --fault)");
  app.add_option("--resume-within", opt.resume_within_s, "seconds a case may take to be on the star again")
      ->check(CLI::Range(10.0, 3600.0));
  app.add_option("--mode", opt.mode,
                 "what the station tracks the star in: PROGRAM (the predicts), AUTOTRACK or AUGMENT (the "
                 "sim's receiver signal from the star)")
      ->check(CLI::IsMember({"PROGRAM", "AUTOTRACK", "AUGMENT"}));
  if (const int rc = meridian::node::parse_command_line(app, argc, argv); rc >= 0) return rc;
  for (const auto& c : opt.cases) {
    const auto colon = c.find(':');
    if (colon == std::string::npos || !find_fault(c.substr(colon + 1))) {
      std::cerr << "meridian-faults: --case " << c
                << ": expected PROCESS:FAULT, FAULT one of kill, stop0.5, "
                   "stop5, restart\n";
      return 2;
    }
  }
  const fs::path bin = fs::canonical("/proc/self/exe").parent_path();
  std::set<std::string> known(std::begin(meridian::config::kStationProcesses),
                              std::end(meridian::config::kStationProcesses));
  for (const auto& p : opt.processes)
    if (!known.count(p) || !fs::exists(bin / p)) {
      std::cerr << "meridian-faults: --process " << p << ": not a station process built in " << bin << "\n";
      return 2;
    }
  for (const auto& c : opt.cases)
    if (!known.count(c.substr(0, c.find(':')))) {
      std::cerr << "meridian-faults: --case " << c << ": not a station process\n";
      return 2;
    }
  if (opt.cases.empty() && opt.processes.empty())
    for (const char* p : meridian::config::kStationProcesses)
      if (fs::exists(bin / p)) opt.processes.push_back(p);
  if (opt.cases.empty() && opt.fault_names.empty())
    for (const auto& f : faults()) opt.fault_names.push_back(f.name);
  if (!opt.cases.empty() && !opt.processes.empty() && opt.fault_names.empty())
    for (const auto& f : faults()) opt.fault_names.push_back(f.name);
  try {
    Matrix m(opt, bin);
    return m.run_all();
  } catch (const std::exception& e) {
    std::cerr << "meridian-faults: " << e.what() << "\n";
    return 1;
  }
}
