// Gateway conversions.
#include "gateway_core.hpp"

#include <cmath>

#include "hwlink/link.hpp"

namespace meridian::gateway {

void to_encoder(const meridian::hw::Frame& f, const GatewayParams& p, bool available, std::uint64_t seq,
                meridian::msg::Encoder& out) {
  out.antenna(p.antenna);
  out.tai_ns(f.tai_ns());
  out.seq(seq);
  out.tick(f.tick());
  out.watchdog_tripped(f.watchdog_tripped());
  out.interlock_open(f.has_health() && !f.health().interlocks_ok());
  for (int i = 0; i < 2; ++i) {
    auto& a = out.axis()[static_cast<std::size_t>(i)];
    if (i >= f.axis_size()) {
      a.available(false);
      continue;
    }
    const auto& h = f.axis(i);
    const bool finite = std::isfinite(h.encoder_rad()) && std::isfinite(h.tach_v());
    a.angle_rad(h.encoder_rad());
    a.tach_v(h.tach_v());
    a.rate_rad_s(h.tach_v() / p.tach_gain_v_rad_s);
    a.limit_pos(h.limit_pos());
    a.limit_neg(h.limit_neg());
    a.brake_engaged(h.brake_engaged());
    a.valve_current_ma(h.valve_current_ma());
    a.available(available && finite);
  }
}

void to_health(const meridian::hw::Frame& f, const GatewayParams& p, bool link_up, std::uint64_t seq,
               meridian::msg::Health& out) {
  out.antenna(p.antenna);
  out.tai_ns(f.tai_ns());
  out.seq(seq);
  out.link_up(link_up);
  out.interlocks_ok(f.health().interlocks_ok());
  out.breakers_ok(f.health().breakers_ok());
  auto& ch = out.channels();
  ch.clear();
  auto add = [&](const std::string& name, const std::string& unit, double value, double ripple) {
    if (ch.size() >= 64) return;
    meridian::msg::HealthChannel c;
    c.name(name);
    c.unit(unit);
    c.value(value);
    c.ripple(ripple);
    ch.push_back(c);
  };
  for (const auto& c : f.health().channels()) add(c.name(), c.unit(), c.value(), c.ripple());
  for (int i = 0; i < f.axis_size(); ++i) {
    const auto& a = f.axis(i);
    const std::string n = std::to_string(i + 1);
    add("p1_" + n, "Pa", a.p1_pa(), 0);
    add("p2_" + n, "Pa", a.p2_pa(), 0);
    add("p3_" + n, "Pa", a.p3_pa(), 0);
    add("p4_" + n, "Pa", a.p4_pa(), 0);
    add("p5_" + n, "Pa", a.p5_pa(), 0);
    add("dp1_" + n, "Pa", a.dp1_pa(), 0);
    add("dp2_" + n, "Pa", a.dp2_pa(), 0);
    add("q1_" + n, "m3/s", a.q1_m3_s(), 0);
    add("q2_" + n, "m3/s", a.q2_m3_s(), 0);
    add("valve_current_" + n, "mA", a.valve_current_ma(), 0);
    add("synchro_" + n, "rad", a.synchro_rad(), 0);
    add("dp_motor_" + n, "Pa", a.dp_motor_pa(), 0);
  }
  add("hw_watchdog_tripped", "bool", f.watchdog_tripped() ? 1.0 : 0.0, 0);
}

void to_receiver(const meridian::hw::Frame& f, const GatewayParams& p, std::uint64_t seq,
                 meridian::msg::Receiver& out) {
  out.antenna(p.antenna);
  out.tai_ns(f.tai_ns());
  out.seq(seq);
  out.tick(f.tick());
  out.error_x_v(f.receiver().error_x_v());
  out.error_y_v(f.receiver().error_y_v());
  out.agc_v(f.receiver().agc_v());
  out.lock(f.receiver().lock());
}

std::string check_hello(const meridian::hw::Hello& h, const GatewayParams& p) {
  if (h.protocol_version() != meridian::hwlink::kProtocolVersion)
    return "hardware speaks protocol version " + std::to_string(h.protocol_version()) + ", this gateway " +
           std::to_string(meridian::hwlink::kProtocolVersion);
  if (h.antenna() != p.antenna)
    return "hardware is antenna '" + h.antenna() + "', station is '" + p.antenna + "'";
  if (!(std::isfinite(h.period_s()) && h.period_s() >= p.min_period_s && h.period_s() <= p.max_period_s))
    return "implausible frame period " + std::to_string(h.period_s()) + " s (must be within [" +
           std::to_string(p.min_period_s) + ", " + std::to_string(p.max_period_s) + "] s)";
  return "";
}

std::string non_finite_axes(const meridian::hw::Frame& f) {
  std::string out;
  for (int i = 0; i < f.axis_size(); ++i) {
    const auto& a = f.axis(i);
    if (!(std::isfinite(a.encoder_rad()) && std::isfinite(a.tach_v())))
      out += (out.empty() ? "axis " : ", axis ") + std::to_string(i + 1);
  }
  return out;
}

std::string to_hardware(const meridian::msg::DriveCommand& d, const GatewayParams& p,
                        std::uint64_t latest_tick, bool have_frame, meridian::hw::ToHardware& out) {
  if (d.antenna() != p.antenna) return "drive for antenna '" + d.antenna() + "'";
  if (!have_frame) return "no hardware frame yet";
  if (d.tick() > latest_tick) return "drive answers tick " + std::to_string(d.tick()) + " not yet framed";
  if (d.tick() + 1 < latest_tick) {
    return "stale drive: answers tick " + std::to_string(d.tick()) + ", hardware is at " +
           std::to_string(latest_tick);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    const double v = d.valve_ma()[i];
    if (!std::isfinite(v)) return "non-finite valve drive on axis " + std::to_string(i + 1);
    if (std::abs(v) > 1.5 * p.drive_limit_ma)
      return "valve drive " + std::to_string(v) + " mA beyond 1.5 x the drive limit";
  }
  auto* cmd = out.mutable_drive();
  cmd->Clear();
  cmd->set_answers_tick(d.tick());
  for (std::size_t i = 0; i < 2; ++i) {
    auto* a = cmd->add_axis();
    a->set_valve_ma(d.valve_ma()[i]);
    a->set_brake_release(d.brake_release()[i]);
    a->set_enable(d.enable()[i]);
  }
  return "";
}

}  // namespace meridian::gateway
