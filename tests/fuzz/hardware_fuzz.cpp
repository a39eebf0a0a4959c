// Fuzz target: the hardware protocol stream, both directions. Bytes are cut into delimited messages; each
// frame goes through the gateway's conversions and each command through the sim's checks. Nothing may
// crash, and a non-finite drive must never be taken.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "config/station.hpp"
#include "gateway_core.hpp"
#include "hardware_sim.hpp"
#include "hwlink/link.hpp"

namespace {
meridian::config::Station station() {
  meridian::config::Station s;
  s.set_name("fuzz");
  s.mutable_site()->set_latitude_deg(39);
  s.mutable_mount()->set_type(meridian::config::XY);
  for (int i = 0; i < 2; ++i) {
    auto* a = s.mutable_mount()->add_axis();
    a->set_min_deg(-85);
    a->set_max_deg(85);
    a->set_max_rate_deg_s(5);
    a->set_max_accel_deg_s2(10);
  }
  s.mutable_plant()->set_rate_hz(1000);
  return s;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const meridian::config::Station st = station();
  // Invalid UTF-8 in string fields is refused by the parser, which logs each; keep the run quiet.
  static const bool quiet = (google::protobuf::SetLogHandler(nullptr), true);
  (void)quiet;
  const meridian::gateway::GatewayParams params{"fuzz", 100.0, 10.0};
  std::string from_hw(reinterpret_cast<const char*>(data), size);
  std::string to_hw = from_hw;
  bool malformed = false;
  std::string error;
  for (int n = 0; n < 64; ++n) {
    meridian::hw::FromHardware m;
    if (!meridian::hwlink::take_delimited(from_hw, m, malformed, error)) {
      if (!malformed) break;
      continue;
    }
    if (m.has_frame()) {
      meridian::msg::Encoder e;
      meridian::msg::Health h;
      meridian::msg::Receiver r;
      meridian::gateway::to_encoder(m.frame(), params, true, 1, e);
      meridian::gateway::to_health(m.frame(), params, true, 1, h);
      meridian::gateway::to_receiver(m.frame(), params, 1, r);
      for (const auto& a : e.axis()) {
        if (a.available() && !std::isfinite(a.angle_rad())) __builtin_trap();
      }
    }
  }
  meridian::sim::HardwareSim hw(st, 0.05, 1'767'225'637'000'000'000LL);
  for (int n = 0; n < 64; ++n) {
    meridian::hw::ToHardware m;
    if (!meridian::hwlink::take_delimited(to_hw, m, malformed, error)) {
      if (!malformed) break;
      continue;
    }
    if (m.has_drive()) {
      const std::string why = hw.apply(m.drive());
      if (why.empty()) {
        for (const auto& a : m.drive().axis()) {
          if (!std::isfinite(a.valve_ma())) __builtin_trap();
        }
      }
      hw.advance();
      for (const auto& b : hw.take_recorded())
        if (b.samples_size() > 4096) __builtin_trap();
    }
    if (m.has_burst()) (void)hw.burst(m.burst());
  }
  return 0;
}
