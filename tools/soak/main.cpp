// meridian-soak: a day in the life of a station (docs/reliability.md). It writes one lockstep scenario of
// `--sim-hours` of station time from real element sets: every pass of their satellites above 15 deg in
// PROGRAM (asked for 5 minutes before it rises), a circumpolar star tracked between passes, the AC mains
// frequency pulled down for 5 minutes every hour (the monitor's power alarm raised and cleared), and a
// process killed and started again every hour (predict, the monitor and the recorder in turn). It runs the
// scenario (meridian-scenario, the whole station as real processes) and judges what it recorded:
//  - every pass: PROGRAM all through, its servo error within --pass-rms-mrad and --pass-max-mrad;
//  - every process instance that ran long enough: resident memory grown by less than --rss-growth-kb
//    after the first pass (or after its own first 10 minutes), no more threads or file descriptors than
//    then;
//  - the run exact (lockstep), each injected alarm raised and cleared.
// Writes OUT/soak.json and OUT/soak.md, and prints the table. Exit 0 when all holds, 1 otherwise, 2 on
// bad options.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "astro/elements.hpp"
#include "astro/sgp4.hpp"
#include "astro/topocentric.hpp"
#include "config/station.hpp"
#include "node/cli.hpp"
#include "time/tai.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using meridian::time::TaiNs;

namespace {

struct Options {
  std::string station, antenna, tle, out = "/tmp/meridian-soak", start_utc;
  double sim_hours = 2.0;
  double pass_rms_mrad = 0.1, pass_max_mrad = 0.5,
         rss_growth_kb = 1024.0;  // the reference pass: under 0.2 max
  double min_el_deg = 15.0;
  bool record = false;
  /// The processes killed and started again in turn, one an hour (empty: predict and the monitor, and the
  /// recorder with --record).
  std::vector<std::string> restart;
};

/// Circumpolar at mid-northern latitudes, tracked between passes in turn (ICRS, degrees).
struct Star {
  const char* name;
  double ra_deg, dec_deg;
};
constexpr Star kStars[] = {
    {"Kochab", 222.67636, 74.15550}, {"Polaris", 37.95456, 89.26411}, {"Errai", 354.83666, 77.63231}};

/// The element sets of a TLE file as their own lines (name line included), in file order.
std::vector<std::string> tle_texts(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines, out;
  for (std::string l; std::getline(in, l);) {
    while (!l.empty() && (l.back() == '\r' || l.back() == ' ')) l.pop_back();
    if (!l.empty() && l[0] != '#') lines.push_back(l);
  }
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    if (lines[i].rfind("1 ", 0) == 0 && lines[i + 1].rfind("2 ", 0) == 0) {
      const bool named = i > 0 && lines[i - 1].rfind("1 ", 0) != 0 && lines[i - 1].rfind("2 ", 0) != 0;
      out.push_back((named ? lines[i - 1] + "\n" : std::string()) + lines[i] + "\n" + lines[i + 1] + "\n");
      ++i;
    }
  }
  return out;
}

/// Protobuf text format's string escaping for the few characters a TLE can hold.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\n')
      out += "\\n";
    else if (c == '"' || c == '\\')
      out += std::string("\\") + c;
    else
      out += c;
  }
  return out + "\"";
}

struct PlannedPass {
  std::string satellite, tle;
  double aos_s, tca_s, los_s, max_el_deg;
};

struct Entry {
  double at_s;
  std::string text;  // the timeline { } or faults { } block
};

std::string fmt_s(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", s);
  return buf;
}

class Soak {
 public:
  Soak(Options o, fs::path bin) : opt_(std::move(o)), bin_(std::move(bin)) {}

  int run() {
    fs::remove_all(opt_.out);
    fs::create_directories(opt_.out);
    plan();
    write_scenario();
    const fs::path run_dir = fs::path(opt_.out) / "run";
    const std::string cmd = "'" + (bin_ / "meridian-scenario").string() + "' '" + scenario_.string() +
                            "' --out '" + run_dir.string() + "'" + (opt_.record ? "" : " --no-record") +
                            " > '" + (fs::path(opt_.out) / "scenario.log").string() + "' 2>&1";
    spdlog::info("soak: {} h of station time from {} ({} passes); the run's log in {}/scenario.log",
                 opt_.sim_hours, start_utc_, passes_.size(), opt_.out);
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = std::system(cmd.c_str());
    wall_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    scenario_rc_ = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    return judge(run_dir);
  }

 private:
  void plan() {
    // A station of several antennas: the soak runs the one --antenna names (its view, its processes).
    const auto whole = meridian::config::load_station(opt_.station);
    if (whole.station.antenna_size() > 0 && opt_.antenna.empty())
      throw std::runtime_error(opt_.station + ": this station has the antennas " +
                               meridian::config::quoted_antenna_names(whole.station) +
                               ": --antenna NAME says which one the soak runs");
    if (whole.station.antenna_size() == 0 && !opt_.antenna.empty())
      throw std::runtime_error("--antenna " + opt_.antenna + ": " + opt_.station +
                               " declares no antennas (a station of one antenna runs without --antenna)");
    const auto file = meridian::config::load_station(opt_.station, opt_.antenna);
    station_ = file.station;
    const auto& s = station_.site();
    const meridian::astro::GeodeticSite site{s.latitude_deg() * meridian::config::kDegToRad,
                                             s.longitude_deg() * meridian::config::kDegToRad, s.height_m()};
    const auto sets = meridian::astro::load_tle(opt_.tle);
    const auto texts = tle_texts(opt_.tle);
    if (sets.empty() || texts.size() != sets.size())
      throw std::runtime_error(opt_.tle + ": no element sets, or sets this tool cannot split");
    const double mask = s.elevation_mask_deg() * meridian::config::kDegToRad;
    const double span_s = opt_.sim_hours * 3600.0;
    // Time 0: given, or 20 minutes before the first pass above min_el_deg within a day of the first
    // element set's epoch (its passes are then near their epoch, where the elements hold).
    TaiNs start = 0;
    std::vector<meridian::astro::Sgp4> sats;
    for (const auto& e : sets) sats.emplace_back(e);
    const TaiNs epoch =
        meridian::time::parse_iso_utc(std::to_string(sets[0].epoch_year) + "-01-01T00:00:00Z") +
        meridian::time::nanoseconds((sets[0].epoch_day - 1.0) * 86400.0);
    if (!opt_.start_utc.empty()) {
      start = meridian::time::parse_iso_utc(opt_.start_utc);
    } else {
      for (const auto& p : meridian::astro::satellite_passes(
               sats[0], site, epoch, epoch + meridian::time::nanoseconds(86400.0), mask))
        if (p.max_el_rad * meridian::config::kRadToDeg >= opt_.min_el_deg) {
          start = p.aos - meridian::time::nanoseconds(1200.0);
          start -= start % meridian::time::nanoseconds(60.0);
          break;
        }
      if (start == 0)
        throw std::runtime_error(opt_.tle + ": no pass above the minimum elevation within a day");
    }
    start_ = start;
    start_utc_ = meridian::time::iso_utc(start);
    start_utc_ = start_utc_.substr(0, 19) + "Z";
    std::vector<PlannedPass> all;
    for (std::size_t i = 0; i < sets.size(); ++i)
      for (const auto& p : meridian::astro::satellite_passes(
               sats[i], site, start, start + meridian::time::nanoseconds(span_s), mask)) {
        const double el = p.max_el_rad * meridian::config::kRadToDeg;
        if (el < opt_.min_el_deg || !p.aos_in_window || !p.los_in_window) continue;
        all.push_back({sets[i].name.empty() ? sets[i].satnum : sets[i].name, texts[i],
                       meridian::time::seconds(p.aos - start), meridian::time::seconds(p.tca - start),
                       meridian::time::seconds(p.los - start), el});
      }
    std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.aos_s < b.aos_s; });
    // Room for the slew before each pass and the star after it; a pass overlapping the last kept is left
    // out (one antenna).
    double free_from = 600.0;
    for (const auto& p : all) {
      if (p.aos_s - 300.0 < free_from || p.los_s + 120.0 > span_s) continue;
      passes_.push_back(p);
      free_from = p.los_s + 300.0;
    }
  }

  bool in_a_pass(double t) const {
    for (const auto& p : passes_)
      if (t > p.aos_s - 420.0 && t < p.los_s + 90.0) return true;
    return false;
  }
  double after_passes(double t) const {
    while (in_a_pass(t)) t += 30.0;
    return t;
  }

  void write_scenario() {
    const double span_s = opt_.sim_hours * 3600.0;
    std::vector<Entry> e;
    // A star from `at` until `until` (the next slew, or the end), asked for again every kStarSpanS: the
    // predict service plans spans of at most 20000 s.
    constexpr double kStarSpanS = 4 * 3600.0;
    auto star = [&](int k, double at, double until, const std::string& label) {
      const Star& s = kStars[k % 3];
      for (double from = at; from < until; from += kStarSpanS) {
        std::ostringstream t;
        t << "timeline { at_s: " << fmt_s(from) << " label: \"" << label << " " << s.name
          << (from == at ? "" : " again") << "\" retarget { name: \"" << s.name << "\" ra_deg: " << s.ra_deg
          << " dec_deg: " << s.dec_deg << " } retarget_from_s: " << fmt_s(from - 60)
          << " retarget_to_s: " << fmt_s(std::min(from + kStarSpanS, until) + 120) << " }\n";
        e.push_back({from, t.str()});
      }
    };
    const double first_until = passes_.empty() ? span_s : passes_.front().aos_s - 300;
    e.push_back({1.0, "timeline { at_s: 1 label: \"star 0 Kochab\" mode: \"PROGRAM\" }\n"});
    if (first_until > kStarSpanS) star(0, kStarSpanS, first_until, "star 0 replanned");
    int k = 0;
    for (const auto& p : passes_) {
      ++k;
      std::ostringstream t;
      t << "timeline { at_s: " << fmt_s(p.aos_s - 300) << " label: \"slew " << k
        << "\" retarget { name: " << quoted(p.satellite) << " tle: " << quoted(p.tle)
        << " } retarget_from_s: " << fmt_s(p.aos_s - 360) << " retarget_to_s: " << fmt_s(p.los_s + 60)
        << " }\n";
      t << "timeline { at_s: " << fmt_s(p.aos_s) << " label: \"pass " << k << " " << p.satellite << "\" }\n";
      e.push_back({p.aos_s - 300, t.str()});
      const double until = static_cast<std::size_t>(k) < passes_.size() ? passes_[k].aos_s - 300 : span_s;
      star(k, p.los_s + 20, until, "star " + std::to_string(k));
    }
    initial_to_s_ = std::min(first_until, kStarSpanS) + 120;
    // Every hour: the mains 5 % low for 5 minutes (the monitor's power alarm), and a process killed and
    // started again 5 s later, outside passes.
    const std::vector<std::string> restarted =
        !opt_.restart.empty() ? opt_.restart
        : opt_.record ? std::vector<std::string>{"meridian-predict", "meridian-monitor", "meridian-recorder"}
                      : std::vector<std::string>{"meridian-predict", "meridian-monitor"};
    for (int h = 0; h < static_cast<int>(std::floor(opt_.sim_hours + 1e-9)); ++h) {
      const double f = after_passes(h * 3600.0 + 1500.0);
      if (f + 300 < span_s - 60) {
        e.push_back({f, "faults { at_s: " + fmt_s(f) + " axis: 0 parameter: \"mains_hz\" factor: 0.95 }\n"});
        e.push_back(
            {f + 300, "faults { at_s: " + fmt_s(f + 300) + " axis: 0 parameter: \"mains_hz\" factor: 1 }\n"});
        ++faults_;
      }
      const double r = after_passes(h * 3600.0 + 2700.0);
      if (r + 60 < span_s) {
        const std::string& p = restarted[static_cast<std::size_t>(h) % restarted.size()];
        e.push_back({r, "timeline { at_s: " + fmt_s(r) + " kill: \"" + p + "\" }\n"});
        e.push_back({r + 5, "timeline { at_s: " + fmt_s(r + 5) + " restart: \"" + p + "\" }\n"});
        restarts_.push_back({r, p});
      }
    }
    std::stable_sort(e.begin(), e.end(), [](const Entry& a, const Entry& b) { return a.at_s < b.at_s; });
    scenario_ = fs::path(opt_.out) / "soak.pbtxt";
    std::ofstream out(scenario_);
    out << "# Written by meridian-soak: " << opt_.sim_hours << " h of station time from " << opt_.tle << "\n"
        << "name: \"soak\"\nstation: " << quoted(fs::absolute(opt_.station).string()) << "\nclock: LOCKSTEP\n"
        << (opt_.antenna.empty() ? std::string() : "antenna: " + (quoted)(opt_.antenna) + "\n")
        << "start_utc: \"" << start_utc_ << "\"\nduration_s: " << fmt_s(span_s) << "\n"
        << "initial { axis_deg: 0 axis_deg: 0 }\n"
        << "target { name: \"Kochab\" ra_deg: " << kStars[0].ra_deg << " dec_deg: " << kStars[0].dec_deg
        << " }\n"
        << "predict_from_s: -60\npredict_to_s: " << fmt_s(initial_to_s_) << "\n";
    for (const auto& x : e) out << x.text;
  }

  /// resources.csv rows by instance (process, pid), in time order.
  struct Row {
    double t, rss_kb;
    int threads, fds;
    double cpu_s;
  };
  std::map<std::pair<std::string, long>, std::vector<Row>> read_resources(const fs::path& csv) const {
    std::map<std::pair<std::string, long>, std::vector<Row>> out;
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream ss(line);
      std::string f[7];
      for (auto& x : f) std::getline(ss, x, ',');
      try {
        out[{f[1], std::stol(f[2])}].push_back(
            {std::stod(f[0]), std::stod(f[3]), std::stoi(f[4]), std::stoi(f[5]), std::stod(f[6])});
      } catch (const std::exception&) {
      }
    }
    return out;
  }

  /// servo_status.csv: scenario time, mode, and the servo error of both axes.
  struct Tick {
    double t;
    bool program;
    double error_rad;
  };
  static std::vector<Tick> read_status(const fs::path& csv) {
    std::vector<Tick> out;
    std::ifstream in(csv);
    std::string line;
    std::getline(
        in, line);  // tick,t_s,mode,cmd1_rad,angle1_rad,err1_rad,drive1_ma,cmd2_rad,angle2_rad,err2_rad,...
    while (std::getline(in, line)) {
      std::istringstream ss(line);
      std::string f[10];
      for (auto& x : f) std::getline(ss, x, ',');
      try {
        out.push_back({std::stod(f[1]), f[2] == "PROGRAM" || f[2] == "MODE_PROGRAM",
                       std::hypot(std::stod(f[5]), std::stod(f[9]))});
      } catch (const std::exception&) {
      }
    }
    return out;
  }
  struct PassFigures {
    std::size_t samples = 0, not_program = 0;
    double rms_mrad = NAN, max_mrad = NAN;
  };
  static PassFigures pass_figures(const std::vector<Tick>& ticks, double from_s, double to_s) {
    PassFigures f;
    double sum2 = 0, mx = 0;
    for (const auto& k : ticks) {
      if (k.t < from_s || k.t > to_s) continue;
      ++f.samples;
      if (!k.program) ++f.not_program;
      sum2 += k.error_rad * k.error_rad;
      mx = std::max(mx, std::isfinite(k.error_rad) ? k.error_rad : 1e9);
    }
    if (f.samples) {
      f.rms_mrad = std::sqrt(sum2 / static_cast<double>(f.samples)) * 1e3;
      f.max_mrad = mx * 1e3;
    }
    return f;
  }

  int judge(const fs::path& run_dir) {
    json report = {{"sim_hours", opt_.sim_hours},
                   {"start_utc", start_utc_},
                   {"tle", opt_.tle},
                   {"wall_s", wall_s_},
                   {"sim_s_per_wall_s", opt_.sim_hours * 3600.0 / wall_s_},
                   {"scenario_exit", scenario_rc_}};
    std::vector<std::string> failures;
    if (scenario_rc_ != 0) failures.push_back("meridian-scenario exited " + std::to_string(scenario_rc_));
    std::ifstream in(run_dir / "summary.json");
    json summary;
    try {
      summary = json::parse(in);
    } catch (const std::exception& ex) {
      failures.push_back(std::string("no summary.json: ") + ex.what());
    }
    const bool have = summary.is_object();
    report["lockstep_exact"] = have ? summary.value("lockstep_exact", false) : false;
    if (have && !summary.value("lockstep_exact", false)) failures.push_back("the lockstep run was not exact");
    // Passes, from every servo tick between AOS and LOS.
    const auto status = read_status(run_dir / "servo_status.csv");
    json passes = json::array();
    for (std::size_t i = 0; i < passes_.size(); ++i) {
      const auto& p = passes_[i];
      const std::string label = "pass " + std::to_string(i + 1) + " " + p.satellite;
      json row = {{"pass", i + 1},
                  {"satellite", p.satellite},
                  {"aos_s", p.aos_s},
                  {"los_s", p.los_s},
                  {"max_el_deg", p.max_el_deg}};
      const PassFigures f = pass_figures(status, p.aos_s, p.los_s);
      row["samples"] = f.samples;
      row["not_program"] = f.not_program;
      row["servo_error_rms_mrad"] = f.rms_mrad;
      row["servo_error_max_mrad"] = f.max_mrad;
      row["ok"] = f.samples > 0 && f.not_program == 0 && f.rms_mrad <= opt_.pass_rms_mrad &&
                  f.max_mrad <= opt_.pass_max_mrad;
      if (!row["ok"].get<bool>())
        failures.push_back(label + ": " + std::to_string(f.samples) + " samples, " +
                           std::to_string(f.not_program) + " not in PROGRAM, servo error " +
                           fmt_s(f.rms_mrad * 1000) + " urad rms, " + fmt_s(f.max_mrad * 1000) + " urad max");
      passes.push_back(row);
    }
    report["passes"] = passes;
    // Footprint: each instance from its reference to its last sample. The reference is the end of the
    // station's first pass (a table, a plan and their buffers are first used then), and never within the
    // instance's own first 10 minutes.
    const double first_los = passes_.empty() ? 600.0 : passes_.front().los_s;
    json procs = json::array();
    for (const auto& [key, rows] : read_resources(run_dir / "resources.csv")) {
      const double ref_t = std::max(first_los, rows.front().t + 600.0);
      const auto ref = std::find_if(rows.begin(), rows.end(), [&](const Row& r) { return r.t >= ref_t; });
      json row = {{"process", key.first},
                  {"pid", key.second},
                  {"from_s", rows.front().t},
                  {"to_s", rows.back().t},
                  {"rss_kb_first", rows.front().rss_kb},
                  {"rss_kb_last", rows.back().rss_kb},
                  {"threads_last", rows.back().threads},
                  {"fds_last", rows.back().fds},
                  {"cpu_s", rows.back().cpu_s}};
      double max_rss = 0;
      for (const auto& r : rows) max_rss = std::max(max_rss, r.rss_kb);
      row["rss_kb_max"] = max_rss;
      if (ref == rows.end() || rows.back().t - ref->t < 1800.0) {
        row["judged"] = false;  // under half an hour after its reference: too short to say
      } else {
        row["judged"] = true;
        row["reference_s"] = ref->t;
        row["rss_growth_kb"] = rows.back().rss_kb - ref->rss_kb;
        row["threads_growth"] = rows.back().threads - ref->threads;
        row["fds_growth"] = rows.back().fds - ref->fds;
        const bool ok = rows.back().rss_kb - ref->rss_kb < opt_.rss_growth_kb &&
                        rows.back().threads <= ref->threads && rows.back().fds <= ref->fds;
        row["ok"] = ok;
        if (!ok)
          failures.push_back(key.first + " (pid " + std::to_string(key.second) + "): grew " +
                             fmt_s(rows.back().rss_kb - ref->rss_kb) + " kB, threads " +
                             std::to_string(ref->threads) + " -> " + std::to_string(rows.back().threads) +
                             ", fds " + std::to_string(ref->fds) + " -> " + std::to_string(rows.back().fds));
      }
      procs.push_back(row);
    }
    report["processes"] = procs;
    // The injected power alarms: raised and cleared, once per injection.
    int power_raised = 0, power_cleared = 0;
    if (have)
      for (const auto& a : summary["alarms"])
        if (a.value("code", "") == "power.ac_frequency") {
          ++power_raised;
          if (!a["cleared_s"].is_null()) ++power_cleared;
        }
    report["mains_faults"] = faults_;
    report["power_alarms_raised"] = power_raised;
    report["power_alarms_cleared"] = power_cleared;
    if (power_raised < faults_ || power_cleared < faults_)
      failures.push_back("mains pulled down " + std::to_string(faults_) +
                         " times: power.ac_frequency raised " + std::to_string(power_raised) + ", cleared " +
                         std::to_string(power_cleared));
    json restarts = json::array();
    for (const auto& [t, p] : restarts_) restarts.push_back({{"at_s", t}, {"process", p}});
    report["restarts"] = restarts;
    if (have) {
      report["lockstep_late_inputs"] = summary.value("lockstep_late_inputs", 0);
      report["servo_status_gaps"] = summary.value("servo_status_gaps", json());
      report["alarms"] = summary["alarms"].size();
    }
    report["failures"] = failures;
    report["ok"] = failures.empty();
    std::ofstream(fs::path(opt_.out) / "soak.json") << report.dump(1) << "\n";
    const std::string md = markdown(report);
    std::ofstream(fs::path(opt_.out) / "soak.md") << md;
    std::cout << md << std::flush;
    return failures.empty() ? 0 : 1;
  }

  static std::string markdown(const json& r) {
    const auto num = [](const json& j, const char* k) {
      return j.contains(k) && j[k].is_number() ? j[k].get<double>() : NAN;
    };
    std::ostringstream o;
    char buf[256];
    std::snprintf(
        buf, sizeof buf,
        "%.1f h of station time from %s in %.0f s wall (%.1f sim s per wall s); lockstep exact: %s; "
        "%zu alarms; mains pulled down %d times, power.ac_frequency raised %d and cleared %d.\n\n",
        r["sim_hours"].get<double>(), r["start_utc"].get<std::string>().c_str(), r["wall_s"].get<double>(),
        r["sim_s_per_wall_s"].get<double>(), r["lockstep_exact"].get<bool>() ? "yes" : "no",
        r.value("alarms", std::size_t{0}), r["mains_faults"].get<int>(), r["power_alarms_raised"].get<int>(),
        r["power_alarms_cleared"].get<int>());
    o << buf;
    o << "| pass | satellite | AOS s | LOS s | max el deg | ticks | not in PROGRAM | servo error rms mrad | "
         "max mrad | "
         "ok |\n"
         "| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n";
    for (const auto& p : r["passes"]) {
      std::snprintf(buf, sizeof buf, "| %d | %s | %.0f | %.0f | %.1f | %zu | %zu | %.4f | %.4f | %s |\n",
                    p["pass"].get<int>(), p["satellite"].get<std::string>().c_str(), p["aos_s"].get<double>(),
                    p["los_s"].get<double>(), p["max_el_deg"].get<double>(), p["samples"].get<std::size_t>(),
                    p["not_program"].get<std::size_t>(), num(p, "servo_error_rms_mrad"),
                    num(p, "servo_error_max_mrad"), p["ok"].get<bool>() ? "yes" : "NO");
      o << buf;
    }
    o << "\n| process | pid | from s | to s | RSS first kB | RSS last kB | RSS max kB | growth after "
         "reference kB | "
         "threads | fds | CPU s | ok |\n"
         "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n";
    for (const auto& p : r["processes"]) {
      const bool judged = p["judged"].get<bool>();
      std::snprintf(
          buf, sizeof buf, "| %s | %ld | %.0f | %.0f | %.0f | %.0f | %.0f | %s | %d%s | %d%s | %.1f | %s |\n",
          p["process"].get<std::string>().c_str(), p["pid"].get<long>(), p["from_s"].get<double>(),
          p["to_s"].get<double>(), p["rss_kb_first"].get<double>(), p["rss_kb_last"].get<double>(),
          p["rss_kb_max"].get<double>(), judged ? fmt_s(p["rss_growth_kb"].get<double>()).c_str() : "—",
          p["threads_last"].get<int>(),
          judged ? (" (" + std::to_string(p["threads_growth"].get<int>()) + ")").c_str() : "",
          p["fds_last"].get<int>(),
          judged ? (" (" + std::to_string(p["fds_growth"].get<int>()) + ")").c_str() : "",
          p["cpu_s"].get<double>(),
          !judged               ? "too short"
          : p["ok"].get<bool>() ? "yes"
                                : "NO");
      o << buf;
    }
    o << "\n";
    for (const auto& f : r["failures"]) o << "- FAILED: " << f.get<std::string>() << "\n";
    return o.str();
  }

  Options opt_;
  fs::path bin_;
  meridian::config::Station station_;
  TaiNs start_ = 0;
  std::string start_utc_;
  std::vector<PlannedPass> passes_;
  int faults_ = 0;
  double initial_to_s_ = 0;
  std::vector<std::pair<double, std::string>> restarts_;
  fs::path scenario_;
  double wall_s_ = 0;
  int scenario_rc_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "meridian-soak: a day in the life of a station in lockstep: passes from real element sets, star "
      "tracks between, faults and restarts every hour; memory, threads and descriptors judged"};
  Options opt;
  app.add_option("--station", opt.station, "the station file")->required()->check(CLI::ExistingFile);
  app.add_option("--antenna", opt.antenna, "of a station of several antennas, the one to run");
  app.add_option("--tle", opt.tle, "element sets whose passes are tracked")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--sim-hours", opt.sim_hours, "hours of station time")->check(CLI::Range(0.25, 168.0));
  app.add_option("--out", opt.out, "where the scenario, its run and soak.{json,md} go");
  app.add_option("--start-utc", opt.start_utc,
                 "station time 0 (default: 20 minutes before the first element set's first pass)");
  app.add_option("--pass-rms-mrad", opt.pass_rms_mrad, "a pass's servo error bound, rms")
      ->check(CLI::PositiveNumber);
  app.add_option("--pass-max-mrad", opt.pass_max_mrad, "a pass's servo error bound, peak")
      ->check(CLI::PositiveNumber);
  app.add_option("--rss-growth-kb", opt.rss_growth_kb,
                 "resident memory a process may gain after the first pass")
      ->check(CLI::PositiveNumber);
  app.add_flag("--record", opt.record,
               "record every topic (MCAP; several GB for a day) and restart the recorder too");
  app.add_option("--restart", opt.restart,
                 "the processes killed and started again in turn, one an hour, outside passes (default: "
                 "predict and the monitor, and the recorder with --record)")
      ->check(CLI::IsMember({"meridian-predict", "meridian-monitor", "meridian-recorder"}));
  if (const int rc = meridian::node::parse_command_line(app, argc, argv); rc >= 0) return rc;
  if (!opt.record &&
      std::find(opt.restart.begin(), opt.restart.end(), "meridian-recorder") != opt.restart.end()) {
    std::cerr << "meridian-soak: --restart meridian-recorder: the recorder runs only with --record\n";
    return 2;
  }
  if (!opt.start_utc.empty()) {
    try {
      meridian::time::parse_iso_utc(opt.start_utc);
    } catch (const std::exception& e) {
      std::cerr << "meridian-soak: --start-utc " << opt.start_utc << ": " << e.what() << "\n";
      return 2;
    }
  }
  try {
    Soak s(opt, fs::canonical("/proc/self/exe").parent_path());
    return s.run();
  } catch (const std::exception& e) {
    std::cerr << "meridian-soak: " << e.what() << "\n";
    return 1;
  }
}
