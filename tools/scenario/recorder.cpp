// Recording a scenario run.
#include "recorder.hpp"

#include <set>

#include "idl_json.hpp"

namespace meridian::scenario {

namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::dds::ReaderDepth;

Recorder::Recorder(meridian::dds::Participant& p, const std::string& antenna,
                   const std::filesystem::path& dir, bool tracking)
    : antenna_(antenna),
      status_(p.reader<topic::ServoStatus>(ReaderDepth::kRecord)),
      truth_(p.reader<topic::SimTruth>(ReaderDepth::kRecord)),
      pointing_(p.reader<topic::PointingCommand>(ReaderDepth::kRecord)),
      tracking_(tracking),
      status_file_(dir / "servo_status.csv", std::ios::binary),
      truth_file_(dir / "truth.csv", std::ios::binary),
      status_csv_(status_file_),
      truth_csv_(truth_file_),
      pointing_csv_(pointing_file_) {
  status_csv_.row({"tick", "t_s", "mode", "cmd1_rad", "angle1_rad", "err1_rad", "drive1_ma", "cmd2_rad",
                   "angle2_rad", "err2_rad", "drive2_ma", "cause"});
  truth_csv_.row({"tick", "t_s", "angle1_rad", "rate1_rad_s", "brake1", "angle2_rad", "rate2_rad_s", "brake2",
                  "watchdog", "link_up", "target_valid", "target_az_rad", "target_el_rad", "rf_az_rad",
                  "rf_el_rad", "pointing_error_rad", "drive_age_s"});
  if (tracking_) {
    pointing_file_.open(dir / "pointing.csv", std::ios::binary);
    pointing_csv_.row({"tick", "t_s", "valid", "tracking", "scanning", "limited", "pos1_rad", "vel1_rad_s",
                       "acc1_rad_s2", "pos2_rad", "vel2_rad_s", "acc2_rad_s2", "target"});
  }
}

void Recorder::drain() {
  msg::ServoStatus s;
  while (status_.take(s)) {
    if (!have_t0_ || s.antenna() != antenna_ || status_newest_.repeats(s.tick(), s.tai_ns())) continue;
    meridian::tools::Record r;
    r.tick = s.tick();
    r.t_s = meridian::time::seconds(s.tai_ns() - t0_);
    const char* m = msg::to_string(s.mode());
    r.mode = std::string(m).substr(std::string(m).find('_') + 1);  // MODE_PROGRAM -> PROGRAM
    for (std::size_t i = 0; i < 2; ++i) {
      r.command_rad[i] = s.axis()[i].command_rad();
      r.angle_rad[i] = s.axis()[i].angle_rad();
      r.error_rad[i] = s.axis()[i].error_rad();
      r.drive_ma[i] = s.axis()[i].drive_ma();
    }
    status_csv_ << r.tick << r.t_s << r.mode << r.command_rad[0] << r.angle_rad[0] << r.error_rad[0]
                << r.drive_ma[0] << r.command_rad[1] << r.angle_rad[1] << r.error_rad[1] << r.drive_ma[1]
                << msg::to_string(s.cause());
    status_csv_.end();
    records_.push_back(r);
  }
  msg::SimTruth tr;
  while (truth_.take(tr)) {
    if (!have_t0_ || tr.antenna() != antenna_ || truth_newest_.repeats(tr.tick(), tr.tai_ns())) continue;
    const double t_s = meridian::time::seconds(tr.tai_ns() - t0_);
    truth_csv_ << tr.tick() << t_s;
    for (const auto& a : tr.axis()) truth_csv_ << a.angle_rad() << a.rate_rad_s() << a.brake_level();
    truth_csv_ << tr.watchdog_tripped() << tr.link_up() << tr.target_valid() << tr.target_az_rad()
               << tr.target_el_rad() << tr.rf_az_rad() << tr.rf_el_rad() << tr.pointing_error_rad()
               << tr.drive_age_s();
    truth_csv_.end();
    truth_records_.push_back(
        {t_s, tr.target_valid(), tr.target_az_rad(), tr.target_el_rad(), tr.pointing_error_rad()});
    truth_ticks_.push_back(tr.tick());
  }
  msg::AxisCommand pc;
  while (pointing_.take(pc)) {
    if (!have_t0_ || !tracking_ || pc.antenna() != antenna_ ||
        pointing_newest_.repeats(pc.tick(), pc.tai_ns()))
      continue;
    if (pc.valid()) commands_[pc.tick()] = {pc.axis()[0].position_rad(), pc.axis()[1].position_rad()};
    pointing_csv_ << pc.tick() << meridian::time::seconds(pc.tai_ns() - t0_) << pc.valid() << pc.tracking()
                  << pc.scanning() << pc.limited();
    for (const auto& a : pc.axis())
      pointing_csv_ << a.position_rad() << a.velocity_rad_s() << a.accel_rad_s2();
    pointing_csv_ << pc.target();
    pointing_csv_.end();
  }
}

std::uint64_t Recorder::status_gaps() const {
  std::set<std::uint64_t> ticks;
  for (const auto& r : records_) ticks.insert(r.tick);
  if (ticks.size() < 2) return 0;
  return (*ticks.rbegin() - *ticks.begin() + 1) - ticks.size();
}

void Recorder::close() {
  status_file_.close();
  truth_file_.close();
  if (pointing_file_.is_open()) pointing_file_.close();
}

}  // namespace meridian::scenario
