// Figures of a recorded scenario: per-segment servo error and step response. Pure.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "control/step_metrics.hpp"

namespace meridian::tools {

/// One servo status sample as recorded.
struct Record {
  std::uint64_t tick = 0;
  double t_s = 0.0;  // scenario time
  std::string mode;
  std::array<double, 2> command_rad{};
  std::array<double, 2> angle_rad{};
  std::array<double, 2> error_rad{};
  std::array<double, 2> drive_ma{};
};

/// One sim truth sample: the angle between the true target and the antenna's RF axis.
struct TruthRecord {
  double t_s = 0.0;
  bool target_valid = false;
  double target_az_rad = 0.0;
  double target_el_rad = 0.0;
  double pointing_error_rad = 0.0;
  double predict_error_rad = NAN;  // where the pointing command alone would put the RF axis, vs the target
};

struct Segment {
  std::string label;
  std::string mode;
  double t0_s = 0.0;
  double t1_s = 0.0;
  bool step = false;  // compute step figures (TEST step or MANUAL_POSITION move)
  std::array<double, 2>
      target_rad{};  // commanded end point for a MANUAL_POSITION move (NaN: from the record)
};

struct SegmentFigures {
  double servo_error_rms_mrad = 0.0;
  double servo_error_max_mrad = 0.0;
  std::size_t samples = 0;
  bool has_step = false;
  int step_axis = 0;
  std::array<meridian::control::StepMetrics, 2> step{};
  std::array<double, 2> step_size_rad{};
  std::size_t tracking_samples = 0;  // truth samples with the target known and above the horizon
  double tracking_error_rms_mrad = 0.0;
  double tracking_error_max_mrad = 0.0;
  std::size_t predict_samples = 0;
  double predict_error_rms_mrad = 0.0;
  double predict_error_max_mrad = 0.0;
};

/// Servo error is the root-sum-square of the two axes' command-minus-encoder, in mrad.
SegmentFigures segment_figures(const std::vector<Record>& records, const Segment& segment);
/// Adds the tracking error (sim truth: true target vs true RF axis) over the segment, counting only
/// samples whose target is known and above the horizon.
void add_tracking(const std::vector<TruthRecord>& truth, const Segment& segment, SegmentFigures& f);

/// The summary.json object of one segment.
nlohmann::json segment_json(const Segment& segment, const SegmentFigures& f);

}  // namespace meridian::tools
