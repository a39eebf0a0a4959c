// Fuzz target: the command topics as a hostile peer writes them. The first byte picks the topic; the
// rest is its CDR payload, decoded by the topic's own generated type (what Fast DDS hands a reader), and
// the sample goes through the checks of the service that takes it: the servo's mode request, the
// predict service's table, the pointing service's biases and scan, the autotrack service's scan, the
// monitor's alarm book, the sim's fault injection. Nothing may crash; whatever is accepted is finite and
// within its limits.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "alarm_book.hpp"
#include "config/station.hpp"
#include "dds/fields.hpp"
#include "hardware_sim.hpp"
#include "monitorPubSubTypes.h"
#include "pointing/spiral_scan.hpp"
#include "pointingPubSubTypes.h"
#include "pointing_core.hpp"
#include "predictPubSubTypes.h"
#include "predict_core.hpp"
#include "predict_wire.hpp"
#include "servoPubSubTypes.h"
#include "servo_core.hpp"
#include "simPubSubTypes.h"
#include "time/tai.hpp"
#include "trackPubSubTypes.h"

namespace {

namespace msg = meridian::msg;
using meridian::time::TaiNs;
constexpr TaiNs kNow = 1'800'000'000'000'000'000LL;

const meridian::config::Station& station() {
  static const auto s =
      meridian::config::load_station(std::string(MERIDIAN_SOURCE_DIR) + "/deploy/stations/sim40.pbtxt")
          .station;
  return s;
}

/// Decodes `data` as a sample of T the way a reader does; false when the payload does not decode.
template <class PubSub, class T>
bool decode(const std::uint8_t* data, std::size_t size, T& out) {
  if (size < 4) return false;  // no encapsulation header: Fast DDS drops such a payload before decoding
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  try {
    return type.deserialize(&payload, &out);
  } catch (...) {
    return false;  // Fast CDR's own exceptions for a payload shorter than it says
  }
}

void servo(const msg::ModeCommand& c) {
  static const auto params = meridian::servo::ServoParams::from_station(station());
  meridian::servo::ServoCore core(params);
  using meridian::servo::ServoMode;
  const int m = static_cast<int>(c.mode());
  if (m < 0 || m > static_cast<int>(ServoMode::kFault)) return;  // the node refuses it by number
  meridian::servo::ModeRequest r;
  r.mode = static_cast<ServoMode>(m);
  r.value = {c.value()[0], c.value()[1]};
  if (core.request(r, c.at_tai_ns(), c.seq())) return;  // refused with its cause
  // Accepted: every value it may act on is finite and within its limits.
  for (std::size_t i = 0; i < 2; ++i) {
    if (!std::isfinite(r.value[i])) __builtin_trap();
    if (r.mode == ServoMode::kManualPosition &&
        (r.value[i] < params.limits[i].min_rad || r.value[i] > params.limits[i].max_rad))
      __builtin_trap();
    if (r.mode == ServoMode::kManualRate && std::abs(r.value[i]) > params.manual_rate_limit_rad_s)
      __builtin_trap();
  }
}

void predict(msg::TargetRequest r) {
  // A table is at most a minute here (the service's bound is 20000 s; the fuzzer wants many runs). Out
  // of range times are left as they are: the service refuses them.
  const auto from = r.from_tai_ns();
  if (from >= 0 && from <= meridian::time::kLatestTai && r.to_tai_ns() > from + 60'000'000'000LL)
    r.to_tai_ns(from + 60'000'000'000LL);
  if (r.to_tai_ns() == 0) return;  // "the next pass" searches a day: slow, not a decoder's question
  const auto& s = station();
  const meridian::astro::GeodeticSite site{s.site().latitude_deg() * meridian::config::kDegToRad,
                                           s.site().longitude_deg() * meridian::config::kDegToRad,
                                           s.site().height_m()};
  meridian::predict::Table out;
  const std::string why =
      meridian::predict::build_table(meridian::predict::from_wire(r), site, out, {}, 0.0, 0);
  if (!why.empty()) return;
  for (const auto& row : out.rows)
    if (!std::isfinite(row.az_rad) || !std::isfinite(row.el_rad)) __builtin_trap();
}

void pointing(const msg::PointingRequest& r) {
  static const auto params = meridian::pointing::PointingParams::from_station(station());
  meridian::pointing::PointingCore core(params);
  const double v0 = r.value()[0], v1 = r.value()[1];
  if (!std::isfinite(v0) || !std::isfinite(v1)) return;  // refused by the node
  if (r.action() == msg::POINTING_SCAN_START && core.start_scan(kNow, v0, v1).empty()) {
    if (!meridian::pointing::SpiralScan::check(v0, v1, "v", "r").empty()) __builtin_trap();
    const auto d = core.step(kNow + 1'000'000'000LL);
    (void)d;
  }
}

void autotrack(const msg::AcquireRequest& q) {
  const std::string why =
      meridian::pointing::SpiralScan::check(q.scan_velocity_rad_s(), q.scan_radius_rad(), "v", "r");
  if (why.empty()) {
    const double v = q.scan_velocity_rad_s(), r = q.scan_radius_rad();
    if (!std::isfinite(v) || !std::isfinite(r) || v < 0 || r < 0) __builtin_trap();
    if (v > 0 && r > 0) {
      const meridian::pointing::SpiralScan scan(v, r);
      double x = 0, y = 0;
      scan.offset(0.5 * scan.duration_s(), x, y);
      if (!std::isfinite(x) || !std::isfinite(y)) __builtin_trap();
    }
  }
}

void monitor(const msg::MonitorRequest& r) {
  meridian::monitor::AlarmBook book;
  book.report("servo.fault", true, meridian::monitor::Severity::kCritical, "fuzz", "meridian-servo", kNow);
  namespace fields = meridian::dds::fields;
  if (!fields::first_of(fields::too_long("code", r.code()), fields::too_long("user", r.user()),
                        fields::too_long("why", r.why(), 4 * fields::kMaxName))
           .empty())
    return;  // refused by the node
  switch (r.kind()) {
    case msg::MONITOR_ACK:
      (void)book.acknowledge(r.code(), r.user(), kNow);
      break;
    case msg::MONITOR_MUTE:
      if (!book.mute(r.code(), r.user(), r.why(), r.duration_s(), kNow)) {
        if (!(std::isfinite(r.duration_s()) && r.duration_s() > 0 && r.duration_s() <= 7 * 86400.0))
          __builtin_trap();
      }
      break;
    case msg::MONITOR_UNMUTE:
      (void)book.unmute(r.code(), r.user(), kNow);
      break;
    default:
      break;
  }
  book.tick(kNow + 8LL * 86400 * 1'000'000'000LL);
}

void sim(const msg::SimCommand& c) {
  if (c.action() != msg::SIM_FAULT) return;
  meridian::sim::HardwareSim hw(station(), 0.05, kNow);
  const std::optional<double> factor = c.by_value() ? std::nullopt : std::optional<double>(c.factor());
  const std::optional<double> value = c.by_value() ? std::optional<double>(c.value()) : std::nullopt;
  try {
    hw.inject(static_cast<int>(c.axis()), c.parameter(), factor, value);
  } catch (const std::invalid_argument&) {
    return;  // refused with the reason
  }
  meridian::hw::DriveCommand d;
  for (int i = 0; i < 2; ++i) d.add_axis();
  // An accepted fault keeps the plant finite (five ticks, braked, undriven).
  for (int k = 0; k < 5; ++k) {
    const auto f = hw.frame(false);
    d.set_answers_tick(f.tick());
    (void)hw.apply(d);
    hw.advance();
  }
  for (int i = 0; i < 2; ++i)
    if (!std::isfinite(hw.axis(i).state().load_angle_rad)) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t topic = data[0] % 6;
  ++data;
  --size;
  switch (topic) {
    case 0: {
      msg::ModeCommand c;
      if (decode<msg::ModeCommandPubSubType>(data, size, c)) servo(c);
      break;
    }
    case 1: {
      msg::TargetRequest r;
      if (decode<msg::TargetRequestPubSubType>(data, size, r)) predict(r);
      break;
    }
    case 2: {
      msg::PointingRequest r;
      if (decode<msg::PointingRequestPubSubType>(data, size, r)) pointing(r);
      break;
    }
    case 3: {
      msg::AcquireRequest r;
      if (decode<msg::AcquireRequestPubSubType>(data, size, r)) autotrack(r);
      break;
    }
    case 4: {
      msg::MonitorRequest r;
      if (decode<msg::MonitorRequestPubSubType>(data, size, r)) monitor(r);
      break;
    }
    case 5: {
      msg::SimCommand c;
      if (decode<msg::SimCommandPubSubType>(data, size, c)) sim(c);
      break;
    }
  }
  return 0;
}
