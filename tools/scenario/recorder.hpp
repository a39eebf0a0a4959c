// What a scenario run records: servo status, sim truth and pointing commands as RFC 4180 CSV files and
// in memory for the figures, and the acks, alarms, autotrack phases and the plan for summary.json.
#pragma once
#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "csv/csv.hpp"
#include "dds/participant.hpp"
#include "metrics.hpp"
#include "time/tai.hpp"

namespace meridian::scenario {

class Recorder {
 public:
  /// Opens the readers (record profiles for control and telemetry) and the CSV files in `dir`.
  Recorder(meridian::dds::Participant& participant, const std::string& antenna,
           const std::filesystem::path& dir, bool tracking);
  /// The scenario's time 0; samples before it is known are not recorded.
  void set_epoch(meridian::time::TaiNs t0) {
    t0_ = t0;
    have_t0_ = true;
  }
  bool has_epoch() const { return have_t0_; }
  /// Takes everything waiting. Safe to call often.
  void drain();
  /// Closes the CSV files.
  void close();

  meridian::dds::Reader<meridian::msg::ServoStatus>& status_reader() { return status_; }
  meridian::dds::Reader<meridian::msg::SimTruth>& truth_reader() { return truth_; }
  meridian::dds::Reader<meridian::msg::AxisCommand>& pointing_reader() { return pointing_; }

  const std::vector<meridian::tools::Record>& records() const { return records_; }
  std::vector<meridian::tools::TruthRecord>& truth_records() { return truth_records_; }
  const std::vector<std::uint64_t>& truth_ticks() const { return truth_ticks_; }
  /// The pointing command's position per tick (valid commands only).
  const std::map<std::uint64_t, std::array<double, 2>>& commands() const { return commands_; }
  /// Servo status ticks the recorder never saw between the first and the last it did (telemetry is best
  /// effort); 0 in an exact run.
  std::uint64_t status_gaps() const;

 private:
  std::string antenna_;
  meridian::dds::Reader<meridian::msg::ServoStatus> status_;
  meridian::dds::Reader<meridian::msg::SimTruth> truth_;
  meridian::dds::Reader<meridian::msg::AxisCommand> pointing_;
  meridian::time::TaiNs t0_ = 0;
  bool have_t0_ = false;
  bool tracking_;
  std::ofstream status_file_, truth_file_, pointing_file_;
  meridian::csv::Writer status_csv_, truth_csv_, pointing_csv_;
  std::vector<meridian::tools::Record> records_;
  std::vector<meridian::tools::TruthRecord> truth_records_;
  std::vector<std::uint64_t> truth_ticks_;
  std::map<std::uint64_t, std::array<double, 2>> commands_;
  /// The newest sample taken of each stream, by (tick, stamp): a stream writer sends its newest sample
  /// again to a reader that matched late (dds::LastSample), and that copy is not a sample of its own.
  struct Newest {
    std::uint64_t tick = 0;
    meridian::time::TaiNs tai = 0;
    bool any = false;
    bool repeats(std::uint64_t k, meridian::time::TaiNs t) {
      if (any && k == tick && t == tai) return true;
      tick = k;
      tai = t;
      any = true;
      return false;
    }
  };
  Newest status_newest_, truth_newest_, pointing_newest_;
};

}  // namespace meridian::scenario
