// The post-pass report: one HTML page from a recording (and the scenario's summary.json when there is
// one) with plots drawn by gnuplot (SVG): servo and tracking error per axis, axis angles against the
// commanded target, the mode timeline, AGC and lock, the alarms, and the segment table.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace meridian::tools {

struct PassReport {
  std::filesystem::path html;  // DIR/index.html
  std::vector<std::filesystem::path> plots;
  std::vector<std::filesystem::path> recordings;  // the files read
  std::uint64_t messages = 0;
};

/// `input`: an MCAP file, or a scenario's output folder (its recording/*.mcap in order and its
/// summary.json). Throws std::runtime_error naming what is missing or wrong (no recording, gnuplot not
/// installed or failing, a payload that does not decode).
PassReport write_pass_report(const std::filesystem::path& input, const std::filesystem::path& out_dir);

}  // namespace meridian::tools
