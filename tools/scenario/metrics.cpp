// Scenario figures.
#include "metrics.hpp"

#include <algorithm>
#include <cmath>

namespace meridian::tools {

SegmentFigures segment_figures(const std::vector<Record>& records, const Segment& seg) {
  SegmentFigures f;
  double sum2 = 0.0;
  std::array<std::vector<double>, 2> t, y;
  std::array<double, 2> y0{}, y1{};
  bool first = true;
  for (const auto& r : records) {
    if (r.t_s < seg.t0_s - 1e-9 || r.t_s >= seg.t1_s - 1e-9) continue;
    const double e = std::hypot(r.error_rad[0], r.error_rad[1]) * 1e3;
    sum2 += e * e;
    f.servo_error_max_mrad = std::max(f.servo_error_max_mrad, e);
    ++f.samples;
    for (std::size_t i = 0; i < 2; ++i) {
      if (first) y0[i] = r.angle_rad[i];
      t[i].push_back(r.t_s);
      y[i].push_back(r.angle_rad[i]);
      y1[i] = r.command_rad[i];  // the command the segment ends on
    }
    first = false;
  }
  if (f.samples) f.servo_error_rms_mrad = std::sqrt(sum2 / static_cast<double>(f.samples));
  if (seg.step && f.samples > 2) {
    for (std::size_t i = 0; i < 2; ++i) {
      const double target = std::isfinite(seg.target_rad[i]) ? seg.target_rad[i] : y1[i];
      f.step_size_rad[i] = target - y0[i];
      f.step[i] = std::abs(f.step_size_rad[i]) > 1e-6
                      ? meridian::control::step_metrics(t[i], y[i], y0[i], target)
                      : meridian::control::StepMetrics{};
    }
    f.step_axis = std::abs(f.step_size_rad[1]) > std::abs(f.step_size_rad[0]) + 1e-9 ? 1 : 0;
    f.has_step = std::abs(f.step_size_rad[f.step_axis]) > 1e-4;
  }
  return f;
}

void add_tracking(const std::vector<TruthRecord>& truth, const Segment& seg, SegmentFigures& f) {
  double sum2 = 0.0;
  f.tracking_samples = 0;
  f.tracking_error_max_mrad = 0.0;
  for (const auto& r : truth) {
    if (r.t_s < seg.t0_s - 1e-9 || r.t_s >= seg.t1_s - 1e-9 || !r.target_valid || r.target_el_rad < 0.0)
      continue;
    const double e = r.pointing_error_rad * 1e3;
    sum2 += e * e;
    f.tracking_error_max_mrad = std::max(f.tracking_error_max_mrad, e);
    ++f.tracking_samples;
  }
  f.tracking_error_rms_mrad =
      f.tracking_samples ? std::sqrt(sum2 / static_cast<double>(f.tracking_samples)) : 0.0;
  double p2 = 0.0;
  f.predict_samples = 0;
  f.predict_error_max_mrad = 0.0;
  for (const auto& r : truth) {
    if (r.t_s < seg.t0_s - 1e-9 || r.t_s >= seg.t1_s - 1e-9 || !r.target_valid || r.target_el_rad < 0.0 ||
        !std::isfinite(r.predict_error_rad))
      continue;
    const double e = r.predict_error_rad * 1e3;
    p2 += e * e;
    f.predict_error_max_mrad = std::max(f.predict_error_max_mrad, e);
    ++f.predict_samples;
  }
  f.predict_error_rms_mrad = f.predict_samples ? std::sqrt(p2 / static_cast<double>(f.predict_samples)) : 0.0;
}

nlohmann::json segment_json(const Segment& seg, const SegmentFigures& f) {
  nlohmann::json j = {{"label", seg.label},
                      {"mode", seg.mode},
                      {"t0_s", seg.t0_s},
                      {"t1_s", seg.t1_s},
                      {"samples", f.samples},
                      {"servo_error_rms_mrad", f.servo_error_rms_mrad},
                      {"servo_error_max_mrad", f.servo_error_max_mrad}};
  if (f.tracking_samples) {
    j["tracking_error_rms_mrad"] = f.tracking_error_rms_mrad;
    j["tracking_error_max_mrad"] = f.tracking_error_max_mrad;
    j["tracking_samples"] = f.tracking_samples;
  }
  if (f.predict_samples) {
    // The error of the pointing command itself (predicts, misalignment, model): the antenna following its
    // command exactly would have it.
    j["predict_error_rms_mrad"] = f.predict_error_rms_mrad;
    j["predict_error_max_mrad"] = f.predict_error_max_mrad;
  }
  if (f.has_step) {
    auto one = [](const meridian::control::StepMetrics& m, double size) {
      return nlohmann::json{{"size_deg", size * 57.29577951308232},
                            {"overshoot_pct", m.overshoot_pct},
                            {"rise_s", m.rise_s},
                            {"settling_s", m.settling_s},
                            {"settled", m.settled},
                            {"ppi", m.ppi},
                            {"ppi_type1", m.ppi_type1}};
    };
    const auto a = static_cast<std::size_t>(f.step_axis);
    nlohmann::json step = one(f.step[a], f.step_size_rad[a]);
    step["axis"] = f.step_axis + 1;
    step["axes"] =
        nlohmann::json::array({one(f.step[0], f.step_size_rad[0]), one(f.step[1], f.step_size_rad[1])});
    j["step"] = step;
  }
  return j;
}

}  // namespace meridian::tools
