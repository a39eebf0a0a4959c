// The post-pass report (pass_report.hpp).
#include "pass_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "recording.hpp"
#include "time/tai.hpp"

namespace meridian::tools {

namespace fs = std::filesystem;
namespace md = meridian::dds;
namespace mc = meridian::mcap;
using nlohmann::json;

namespace {

constexpr double kMrad = 1e3;
constexpr double kDeg = 180.0 / M_PI;

struct Series {
  std::vector<double> t;
  std::vector<std::vector<double>> y;  // columns
  explicit Series(std::size_t columns = 1) : y(columns) {}
  void add(double time, std::initializer_list<double> values) {
    t.push_back(time);
    std::size_t i = 0;
    for (double v : values) y[i++].push_back(v);
  }
  bool empty() const { return t.empty(); }
};

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string bare(const std::string& idl) {  // MODE_PROGRAM -> PROGRAM
  const auto p = idl.find('_');
  return p == std::string::npos ? idl : idl.substr(p + 1);
}

/// Writes t and the columns, every k-th row so that a plot holds at most ~3000 points per line.
void write_data(const fs::path& file, const Series& s) {
  std::ofstream out(file);
  const std::size_t k = std::max<std::size_t>(1, s.t.size() / 3000 + 1);
  for (std::size_t i = 0; i < s.t.size(); i += k) {
    out << s.t[i];
    for (const auto& c : s.y) out << ' ' << (std::isfinite(c[i]) ? std::to_string(c[i]) : std::string("NaN"));
    out << '\n';
  }
}

std::string gp_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

struct Plot {
  std::string file;   // name.svg
  std::string title;  // the heading over it
  std::string script;
};

void run_gnuplot(const fs::path& dir, const std::vector<Plot>& plots) {
  const fs::path script = dir / "plots.gp";
  {
    std::ofstream gp(script);
    gp << "set datafile missing 'NaN'\nset grid lc rgb '#d0d0d0'\nset key outside right top\n"
          "set border lc rgb '#505050'\nset xlabel 'time since start (s)'\n";
    for (const auto& p : plots) {
      gp << "reset session\nset datafile missing 'NaN'\nset grid lc rgb '#d0d0d0'\nset key outside right "
            "top\n"
            "set xlabel 'time since start (s)'\n"
            "set terminal svg size 1000,330 dynamic font 'sans,12' background rgb 'white'\n"
         << "set output " << gp_quote((dir / p.file).string()) << "\n"
         << p.script << "\nunset output\n";
    }
  }
  const std::string cmd = "gnuplot " + gp_quote(script.string()) + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run gnuplot");
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, pipe)) out += buf;
  const int rc = pclose(pipe);
  if (rc != 0) {
    if (out.find("not found") != std::string::npos || WEXITSTATUS(rc) == 127)
      throw std::runtime_error("gnuplot is not installed (Debian: apt-get install gnuplot-nox)");
    throw std::runtime_error("gnuplot failed on " + script.string() + ": " + out);
  }
}

std::vector<fs::path> find_recordings(const fs::path& input, json& summary) {
  std::vector<fs::path> files;
  if (fs::is_regular_file(input)) {
    files.push_back(input);
    const fs::path s = input.parent_path().parent_path() / "summary.json";
    if (input.parent_path().filename() == "recording" && fs::exists(s))
      summary = json::parse(std::ifstream(s));
    return files;
  }
  if (!fs::is_directory(input)) throw std::runtime_error(input.string() + ": no such file or folder");
  const fs::path rec = fs::exists(input / "recording") ? input / "recording" : input;
  for (const auto& e : fs::directory_iterator(rec))
    if (e.path().extension() == ".mcap") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::runtime_error(rec.string() + ": no recording (*.mcap) here");
  if (fs::exists(input / "summary.json")) summary = json::parse(std::ifstream(input / "summary.json"));
  return files;
}

std::string number(double v, int digits = 4) {
  if (!std::isfinite(v)) return "—";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

std::string cell_of(const json& v) {
  if (v.is_null()) return "—";
  if (v.is_number_float()) return number(v.get<double>());
  if (v.is_string()) return html_escape(v.get<std::string>());
  return html_escape(v.dump());
}

}  // namespace

PassReport write_pass_report(const fs::path& input, const fs::path& out_dir) {
  json summary;
  PassReport rep;
  rep.recordings = find_recordings(input, summary);
  fs::create_directories(out_dir);

  Series servo_err(2), angles(2), target(2), track(2), truth(1), agc(2), modes(1);
  std::vector<std::string> mode_names;
  std::vector<std::pair<double, std::string>> mode_changes;
  std::map<std::string, json> alarm_records;  // code -> newest AlarmState
  std::map<std::string, std::uint64_t> per_topic;
  json counters = json::object(), recording_meta = json::object();
  std::int64_t t0 = summary.contains("epoch_tai_ns") ? summary["epoch_tai_ns"].get<std::int64_t>() : 0;
  std::vector<std::string> stopped;
  struct Pending {  // samples before t0 is known (no epoch in a bare recording: the first servo status)
    std::string topic;
    json v;
  };
  std::vector<Pending> pending;
  std::string last_mode;

  auto handle = [&](const std::string& topic, const json& v) {
    const double t = static_cast<double>(v.value("tai_ns", std::int64_t{0}) - t0) * 1e-9;
    if (topic == "meridian/servo/status") {
      const auto& a = v["axis"];
      servo_err.add(t, {a[0]["error_rad"].get<double>() * kMrad, a[1]["error_rad"].get<double>() * kMrad});
      angles.add(t, {a[0]["angle_rad"].get<double>() * kDeg, a[1]["angle_rad"].get<double>() * kDeg});
      const std::string m = bare(v["mode"].get<std::string>());
      auto it = std::find(mode_names.begin(), mode_names.end(), m);
      if (it == mode_names.end()) {
        mode_names.push_back(m);
        it = mode_names.end() - 1;
      }
      modes.add(t, {static_cast<double>(it - mode_names.begin())});
      if (m != last_mode) mode_changes.emplace_back(t, m);
      last_mode = m;
    } else if (topic == "meridian/pointing/command") {
      if (v["valid"].get<bool>()) {
        const auto& a = v["axis"];
        target.add(t, {a[0]["position_rad"].get<double>() * kDeg, a[1]["position_rad"].get<double>() * kDeg});
      }
    } else if (topic == "meridian/autotrack/error") {
      if (v["valid"].get<bool>())
        track.add(t, {v["error_rad"][0].get<double>() * kMrad, v["error_rad"][1].get<double>() * kMrad});
    } else if (topic == "meridian/sim/truth") {
      if (v["target_valid"].get<bool>()) truth.add(t, {v["pointing_error_rad"].get<double>() * kMrad});
    } else if (topic == "meridian/hw/receiver") {
      agc.add(t, {v["agc_v"].get<double>(), v["lock"].get<bool>() ? 1.0 : 0.0});
    } else if (topic == "meridian/monitor/alarm") {
      alarm_records[v["code"].get<std::string>()] = v;
    }
  };
  const std::set<std::string> wanted = {"meridian/servo/status",    "meridian/pointing/command",
                                        "meridian/autotrack/error", "meridian/sim/truth",
                                        "meridian/hw/receiver",     "meridian/monitor/alarm"};
  for (const auto& f : rep.recordings) {
    const auto s = mc::read(f, [&](const mc::Channel& ch, const mc::Message& m) {
      ++per_topic[ch.topic];
      ++rep.messages;
      if (!wanted.count(ch.topic)) return;
      const auto* info = md::find_topic(ch.topic);
      if (!info) return;
      json v = decode_payload(*info, m.data);
      if (t0 == 0 && ch.topic == "meridian/servo/status") t0 = v["tai_ns"].get<std::int64_t>();
      if (t0 == 0) {
        pending.push_back({ch.topic, std::move(v)});
        return;
      }
      if (!pending.empty()) {
        for (auto& p : pending) handle(p.topic, p.v);
        pending.clear();
      }
      handle(ch.topic, v);
    });
    for (const auto& [name, meta] : s.metadata) {
      if (name == "meridian.counters") counters = meta;
      if (name == "meridian.recording") recording_meta = meta;
    }
    if (!s.stopped.empty()) stopped.push_back(s.stopped);
  }

  // The plots.
  std::vector<Plot> plots;
  auto data = [&](const std::string& name, const Series& s) {
    write_data(out_dir / name, s);
    return gp_quote((out_dir / name).string());
  };
  if (!servo_err.empty()) {
    const auto d = data("servo_error.dat", servo_err);
    plots.push_back({"servo_error.svg", "Servo error per axis (command − encoder)",
                     "set ylabel 'mrad'\nplot " + d +
                         " using 1:2 with lines lw 1.2 lc rgb '#1f77b4' title 'axis 1', " + d +
                         " using 1:3 with lines lw 1.2 lc rgb '#d62728' title 'axis 2'"});
    // The target first, thick and light; the axes over it.
    const auto a = data("angles.dat", angles);
    std::string cmd = "set ylabel 'deg'\nplot ";
    if (!target.empty()) {
      const auto g = data("target.dat", target);
      cmd += g + " using 1:2 with lines lw 6 lc rgb '#a6cee3' title 'target, axis 1', " + g +
             " using 1:3 with lines lw 6 lc rgb '#fbb4ae' title 'target, axis 2', ";
    }
    cmd += a + " using 1:2 with lines lw 1.5 lc rgb '#1f77b4' title 'axis 1', " + a +
           " using 1:3 with lines lw 1.5 lc rgb '#d62728' title 'axis 2'";
    plots.push_back({"angles.svg", "Axis angles and the commanded target", cmd});
    std::string tics;
    for (std::size_t i = 0; i < mode_names.size(); ++i)
      tics += (i ? ", " : "") + gp_quote(mode_names[i]) + " " + std::to_string(i);
    const auto m = data("modes.dat", modes);
    plots.push_back({"modes.svg", "Servo mode",
                     "set ytics (" + tics + ")\nset yrange [-0.5:" + std::to_string(mode_names.size() - 0.5) +
                         "]\nunset key\nplot " + m + " using 1:2 with steps lw 2 lc rgb '#9467bd'"});
  }
  if (!truth.empty())
    plots.push_back({"tracking_error.svg", "Tracking error (the sim's truth: RF axis to the true target)",
                     "set ylabel 'mrad'\nset logscale y\nunset key\nplot " + data("truth.dat", truth) +
                         " using 1:2 with lines lw 1.2 lc rgb '#000000'"});
  if (!track.empty()) {
    const auto d = data("track.dat", track);
    plots.push_back({"track_error.svg", "Track error from the receiver (valid samples)",
                     "set ylabel 'mrad'\nplot " + d +
                         " using 1:2 with points pt 7 ps 0.2 lc rgb '#1f77b4' title 'axis 1', " + d +
                         " using 1:3 with points pt 7 ps 0.2 lc rgb '#d62728' title 'axis 2'"});
  }
  if (!agc.empty()) {
    const auto d = data("receiver.dat", agc);
    plots.push_back(
        {"receiver.svg", "Receiver AGC and lock",
         "set ylabel 'AGC (V)'\nset y2label 'lock'\nset y2range [-0.1:1.5]\nset y2tics (0, 1)\nplot " + d +
             " using 1:2 with lines lw 1.2 lc rgb '#17becf' title 'AGC', " + d +
             " using 1:3 axes x1y2 with steps lw 1.5 lc rgb '#7f7f7f' title 'lock'"});
  }
  if (!plots.empty()) run_gnuplot(out_dir, plots);
  for (const auto& p : plots) rep.plots.push_back(out_dir / p.file);

  // The page.
  std::ostringstream h;
  const std::string title = summary.contains("scenario") ? summary["scenario"].get<std::string>()
                                                         : rep.recordings.front().filename().string();
  h << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Pass report: "
    << html_escape(title)
    << "</title>\n<style>body{font-family:sans-serif;margin:24px;color:#222;max-width:1100px}"
       "h1{font-size:1.5em;margin-bottom:0}h2{font-size:1.15em;margin-top:28px;border-bottom:1px solid #ccc}"
       "table{border-collapse:collapse;font-size:.9em}td,th{border:1px solid #ccc;padding:3px "
       "8px;text-align:right}"
       "th{background:#f2f2f2}td.l,th.l{text-align:left}.meta{color:#555}.warn{color:#a00}"
       "img{max-width:100%;display:block;margin:6px 0 14px}</style></head><body>\n";
  h << "<h1>Pass report: " << html_escape(title) << "</h1>\n<p class=\"meta\">";
  if (summary.contains("station"))
    h << "station " << html_escape(summary["station"].get<std::string>()) << " · ";
  if (summary.contains("antenna") && summary["antenna"].is_string() &&
      summary["antenna"] != summary["station"])
    h << "antenna " << html_escape(summary["antenna"].get<std::string>()) << " · ";
  if (summary.contains("target"))
    h << "target " << html_escape(summary["target"].get<std::string>()) << " · ";
  if (summary.contains("clock")) h << html_escape(summary["clock"].get<std::string>()) << " · ";
  if (summary.contains("epoch_utc"))
    h << "start " << html_escape(summary["epoch_utc"].get<std::string>()) << " · ";
  h << rep.messages << " messages in " << rep.recordings.size() << " recording(s)";
  if (counters.contains("missed"))
    h << ", " << html_escape(counters["missed"].get<std::string>()) << " missed";
  h << "</p>\n";
  for (const auto& s : stopped) h << "<p class=\"warn\">Recording cut short: " << html_escape(s) << "</p>\n";

  if (summary.contains("segments") && !summary["segments"].empty()) {
    h << "<h2>Segments</h2>\n<table><tr>";
    std::vector<std::string> keys;
    for (const auto& seg : summary["segments"])
      for (const auto& [k, v] : seg.items())
        if (!v.is_structured() && std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    for (const auto& k : keys)
      h << "<th" << (k == "label" || k == "mode" ? " class=\"l\"" : "") << ">" << html_escape(k) << "</th>";
    h << "</tr>\n";
    for (const auto& seg : summary["segments"]) {
      h << "<tr>";
      for (const auto& k : keys)
        h << "<td" << (k == "label" || k == "mode" ? " class=\"l\"" : "") << ">"
          << (seg.contains(k) ? cell_of(seg[k]) : std::string("")) << "</td>";
      h << "</tr>\n";
    }
    h << "</table>\n";
  }
  for (const auto& p : plots)
    h << "<h2>" << html_escape(p.title) << "</h2>\n<img src=\"" << p.file << "\" alt=\""
      << html_escape(p.title) << "\">\n";
  if (!mode_changes.empty()) {
    h << "<h2>Mode changes</h2>\n<table><tr><th>t (s)</th><th class=\"l\">mode</th></tr>\n";
    for (const auto& [t, m] : mode_changes)
      h << "<tr><td>" << number(t, 6) << "</td><td class=\"l\">" << m << "</td></tr>\n";
    h << "</table>\n";
  }
  h << "<h2>Alarms</h2>\n";
  json alarms = summary.contains("alarms") ? summary["alarms"] : json::array();
  if (alarms.empty() && !alarm_records.empty()) {
    for (const auto& record : alarm_records) {
      const auto& code = record.first;
      const auto& a = record.second;  // a name, not a binding: lambdas capture it (clang 14)
      auto rel = [&](const char* f) {
        const auto v = a.value(f, std::int64_t{0});
        return v == 0 ? json(nullptr) : json(static_cast<double>(v - t0) * 1e-9);
      };
      alarms.push_back({{"code", code},
                        {"component", a.value("component", a.value("_component", ""))},
                        {"severity", bare(a.value("highest", ""))},
                        {"raised_s", rel("raised_tai_ns")},
                        {"cleared_s", rel("cleared_tai_ns")},
                        {"acknowledged_by", a.value("acknowledged_by", "")},
                        {"text", a.value("text", "")}});
    }
  }
  if (alarms.empty()) {
    h << "<p>No alarm was raised.</p>\n";
  } else {
    h << "<table><tr><th class=\"l\">code</th><th class=\"l\">component</th><th class=\"l\">severity</th>"
         "<th>raised (s)</th><th>cleared (s)</th><th class=\"l\">acknowledged by</th><th "
         "class=\"l\">text</th></tr>\n";
    for (const auto& a : alarms)
      h << "<tr><td class=\"l\">" << cell_of(a.value("code", json())) << "</td><td class=\"l\">"
        << cell_of(a.value("component", json())) << "</td><td class=\"l\">"
        << cell_of(a.value("severity", json())) << "</td><td>" << cell_of(a.value("raised_s", json()))
        << "</td><td>" << cell_of(a.value("cleared_s", json())) << "</td><td class=\"l\">"
        << cell_of(a.value("acknowledged_by", json())) << "</td><td class=\"l\">"
        << cell_of(a.value("text", json())) << "</td></tr>\n";
    h << "</table>\n";
  }
  h << "<h2>Recording</h2>\n<table><tr><th class=\"l\">topic</th><th>messages</th><th>missed</th></tr>\n";
  for (const auto& [topic, n] : per_topic) {
    const std::string key = "missed." + topic;
    h << "<tr><td class=\"l\">" << html_escape(topic) << "</td><td>" << n << "</td><td>"
      << (counters.contains(key) ? html_escape(counters[key].get<std::string>()) : std::string("—"))
      << "</td></tr>\n";
  }
  h << "</table>\n<p class=\"meta\">";
  for (const auto& f : rep.recordings) h << html_escape(f.string()) << "<br>";
  h << "Times are seconds since "
    << (summary.contains("epoch_utc") ? "the scenario's start" : "the first servo status")
    << " (station time, TAI).</p>\n</body></html>\n";
  rep.html = out_dir / "index.html";
  std::ofstream(rep.html) << h.str();
  return rep;
}

}  // namespace meridian::tools
