// Scenario reports.
#include "report.hpp"

#include <cmath>
#include <cstdio>

#include "config/station.hpp"
#include "idl_json.hpp"

namespace meridian::scenario {

using nlohmann::json;

std::vector<meridian::tools::Segment> segments(const Plan& plan) {
  std::vector<meridian::tools::Segment> out;
  for (const auto& e : plan.timeline) {
    if (e.label.empty()) continue;
    if (!out.empty()) out.back().t1_s = e.at_s;
    meridian::tools::Segment seg;
    seg.label = e.label;
    if (e.mode) {
      const std::string m = meridian::msg::to_string(*e.mode);
      seg.mode = m.substr(m.find('_') + 1);
    } else if (e.acquire) {
      seg.mode =
          std::string("ACQUIRE_") + (*e.acquire == meridian::msg::MODE_AUTOTRACK ? "AUTOTRACK" : "AUGMENT");
    } else {
      seg.mode = out.empty() ? "STANDBY" : out.back().mode;
    }
    seg.t0_s = e.at_s;
    seg.t1_s = plan.scenario.duration_s();
    seg.step = seg.mode == "TEST" || seg.mode == "MANUAL_POSITION";
    seg.target_rad = {NAN, NAN};
    out.push_back(seg);
  }
  return out;
}

namespace {
std::string fmt_s(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "to %.2f s", s);
  return b;
}
}  // namespace

void print_run(const json& summary, const std::vector<meridian::tools::Record>& records,
               const std::vector<meridian::tools::TruthRecord>& truth, meridian::time::TaiNs epoch) {
  std::printf("%-16s %-16s %7s %7s %10s %10s %10s %10s %8s %7s %8s %6s\n", "segment", "mode", "t0_s", "t1_s",
              "servo_rms", "servo_max", "track_rms", "track_max", "OS_pct", "rise_s", "settle_s", "PPI");
  for (const auto& s : summary["segments"]) {
    std::printf("%-16s %-16s %7.2f %7.2f %10.4f %10.4f", s["label"].get<std::string>().c_str(),
                s["mode"].get<std::string>().c_str(), s["t0_s"].get<double>(), s["t1_s"].get<double>(),
                s["servo_error_rms_mrad"].get<double>(), s["servo_error_max_mrad"].get<double>());
    if (s.contains("tracking_error_rms_mrad")) {
      std::printf(" %10.4f %10.4f", s["tracking_error_rms_mrad"].get<double>(),
                  s["tracking_error_max_mrad"].get<double>());
    } else {
      std::printf(" %10s %10s", "-", "-");
    }
    if (s.contains("step")) {
      std::printf(" %8.1f %7.3f %8.3f %6.3f", s["step"]["overshoot_pct"].get<double>(),
                  s["step"]["rise_s"].get<double>(), s["step"]["settling_s"].get<double>(),
                  s["step"]["ppi"].get<double>());
    }
    std::printf("\n");
  }
  std::printf("(servo and tracking errors in mrad)\n");
  if (summary.contains("target") && !truth.empty() && !records.empty()) {
    // The tracking table: every 30 s of the run while the target is up.
    std::printf("\n%-24s %8s %8s %8s %9s %9s %10s %10s\n", "utc", "t_s", "az_deg", "el_deg", "axis1_deg",
                "axis2_deg", "servo_mrad", "track_mrad");
    std::size_t j = 0;
    double next = 0.0;
    const double d = meridian::config::kRadToDeg;
    for (const auto& tr : truth) {
      if (tr.t_s + 1e-9 < next) continue;
      next = std::floor(tr.t_s / 30.0 + 1e-9) * 30.0 + 30.0;
      if (!tr.target_valid || tr.target_el_rad < 0) continue;
      while (j + 1 < records.size() && records[j + 1].t_s <= tr.t_s + 1e-9) ++j;
      const auto& r = records[j];
      std::printf("%-24s %8.1f %8.3f %8.3f %9.3f %9.3f %10.4f %10.4f\n",
                  meridian::time::iso_utc(epoch + meridian::time::nanoseconds(tr.t_s)).c_str(), tr.t_s,
                  std::fmod(tr.target_az_rad * d + 360.0, 360.0), tr.target_el_rad * d, r.angle_rad[0] * d,
                  r.angle_rad[1] * d, std::hypot(r.error_rad[0], r.error_rad[1]) * 1e3,
                  tr.pointing_error_rad * 1e3);
    }
    const auto& plan = summary.value("plan", json::object());
    if (plan.contains("strategy"))
      std::printf("plan: %s, %s\n", plan.value("target", "").c_str(),
                  plan["strategy"].get<std::string>().c_str());
    for (const auto& e : plan.value("events", json::array()))
      std::printf("  %-18s %-16s %s\n", e["severity"].get<std::string>().c_str(),
                  e["code"].get<std::string>().c_str(), e["text"].get<std::string>().c_str());
  }
  // The monitor's alarms of the run (scenario time).
  const auto& alarms = summary.value("alarms", json::array());
  std::printf("alarms: %s\n", alarms.empty() ? "none" : std::to_string(alarms.size()).c_str());
  for (const auto& a : alarms) {
    const std::string cleared = a["cleared_s"].is_null() ? "active" : fmt_s(a["cleared_s"].get<double>());
    std::printf("  %-8s %-24s %-17s raised %8.2f s, %-10s %s\n", a["severity"].get<std::string>().c_str(),
                a["code"].get<std::string>().c_str(), a["component"].get<std::string>().c_str(),
                a["raised_s"].get<double>(), cleared.c_str(),
                a["action_result"].get<std::string>().empty()
                    ? ""
                    : ("action: " + a["action_result"].get<std::string>()).c_str());
  }
}

json compare_summary(const Plan& plan, const std::vector<ModeRuns>& runs, const std::string& out_dir) {
  json cmp = {
      {"scenario", plan.name}, {"segment", "track"}, {"modes", json::object()}, {"lockstep_exact", true}};
  for (const auto& r : runs) {
    json entry;
    for (const auto* part : {&r.measured, &r.noiseless}) {
      for (const auto& seg : (*part)["segments"]) {
        if (seg["label"] == "track") entry[part == &r.measured ? "measured" : "noiseless"] = seg;
      }
      if (!part->value("lockstep_exact", false)) cmp["lockstep_exact"] = false;
    }
    if (!entry.contains("measured") || !entry.contains("noiseless"))
      throw std::runtime_error("compare: the scenario needs a segment labelled \"track\"");
    const auto& a = entry["measured"];
    const auto& b = entry["noiseless"];
    auto part = [](double total, double rest) {
      return std::sqrt(std::max(0.0, total * total - rest * rest));
    };
    entry["tracking_error_rms_mrad"] = a["tracking_error_rms_mrad"];
    if (r.measured.contains("estimate")) entry["estimate"] = r.measured["estimate"];
    entry["tracking_error_max_mrad"] = a["tracking_error_max_mrad"];
    entry["parts"] = {{"servo_lag_rms_mrad", b["servo_error_rms_mrad"]},
                      {"predict_error_rms_mrad", a.at("predict_error_rms_mrad")},
                      {"predict_error_max_mrad", a.at("predict_error_max_mrad")},
                      {"without_receiver_noise_rms_mrad", b["tracking_error_rms_mrad"]},
                      {"receiver_noise_response_rms_mrad", part(a["tracking_error_rms_mrad"].get<double>(),
                                                                b["tracking_error_rms_mrad"].get<double>())}};
    cmp["modes"][r.mode] = entry;
  }
  std::printf("%-10s %10s %10s %10s %10s %10s\n", "mode", "track_rms", "track_max", "noise_rms",
              "nonoise_rms", "servo_rms");
  for (const auto& [m, e] : cmp["modes"].items())
    std::printf("%-10s %10.4f %10.4f %10.4f %10.4f %10.4f\n", m.c_str(),
                e["tracking_error_rms_mrad"].get<double>(), e["tracking_error_max_mrad"].get<double>(),
                e["parts"]["receiver_noise_response_rms_mrad"].get<double>(),
                e["parts"]["without_receiver_noise_rms_mrad"].get<double>(),
                e["parts"]["servo_lag_rms_mrad"].get<double>());
  std::printf("(mrad, segment \"track\") -> %s/summary.json\n", out_dir.c_str());
  return cmp;
}

}  // namespace meridian::scenario
