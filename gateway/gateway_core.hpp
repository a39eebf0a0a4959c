// The gateway's pure core: hardware frames to DDS samples, DDS drives to hardware commands, and the
// rules that keep a stale or non-finite drive from ever reaching the hardware.
#pragma once
#include <cstdint>
#include <string>

#include "hardware.pb.h"
#include "hardwarePubSubTypes.h"

namespace meridian::gateway {

struct GatewayParams {
  std::string antenna;
  double min_period_s = 1.0 / 2000.0;  // a plausible hardware frame period (the servo's rate range)
  double max_period_s = 1.0;
  double tach_gain_v_rad_s = 100.0;  // nominal, to publish a rate beside the volts
  double drive_limit_ma = 10.0;      // a drive beyond 1.5 x this is refused as corrupt
};

/// Encoder sample from a frame. available=false marks every axis unavailable (link down or frame late).
void to_encoder(const meridian::hw::Frame& frame, const GatewayParams& p, bool available, std::uint64_t seq,
                meridian::msg::Encoder& out);
void to_health(const meridian::hw::Frame& frame, const GatewayParams& p, bool link_up, std::uint64_t seq,
               meridian::msg::Health& out);
void to_receiver(const meridian::hw::Frame& frame, const GatewayParams& p, std::uint64_t seq,
                 meridian::msg::Receiver& out);

/// "" when the hardware's Hello is acceptable: this protocol version, this antenna, a finite frame period
/// within [min_period_s, max_period_s]; else why not.
std::string check_hello(const meridian::hw::Hello& hello, const GatewayParams& p);

/// The axes whose encoder or tach is not finite, as words ("axis 2"), "" when none.
std::string non_finite_axes(const meridian::hw::Frame& frame);

/// Converts a drive for the hardware. Returns "" when it may be forwarded, else why not: wrong antenna,
/// non-finite or absurd values, or not answering the newest frame (latest_tick) or the one before.
std::string to_hardware(const meridian::msg::DriveCommand& drive, const GatewayParams& p,
                        std::uint64_t latest_tick, bool have_frame, meridian::hw::ToHardware& out);

}  // namespace meridian::gateway
