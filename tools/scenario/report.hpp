// What a scenario run reports: summary.json (segments with their figures, acks, alarms, plan, exactness)
// and the tables printed at the end of a run.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "metrics.hpp"
#include "plan.hpp"

namespace meridian::scenario {

/// The segments of the timeline: each labelled entry starts one, running to the next labelled entry or
/// the end.
std::vector<meridian::tools::Segment> segments(const Plan& plan);

/// Prints the segment table (and, for a tracking run, the tracking table every 30 s and the plan's
/// announcements) to stdout.
void print_run(const nlohmann::json& summary, const std::vector<meridian::tools::Record>& records,
               const std::vector<meridian::tools::TruthRecord>& truth, meridian::time::TaiNs epoch);

/// The comparison of modes (the 1972 report's section 4.5): each mode with and without receiver noise.
/// `runs` holds {mode, measured summary, noiseless summary}; returns the comparison's summary.json and
/// prints its table.
struct ModeRuns {
  std::string mode;
  nlohmann::json measured, noiseless;
};
nlohmann::json compare_summary(const Plan& plan, const std::vector<ModeRuns>& runs, const std::string& out_dir);

}  // namespace meridian::scenario
