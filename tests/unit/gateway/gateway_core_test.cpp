// The gateway never forwards a stale, future, foreign or non-finite drive.
#include "gateway_core.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mg = meridian::gateway;

namespace {
mg::GatewayParams params() { return {"sim40", 100.0, 10.0}; }
meridian::msg::DriveCommand drive(std::uint64_t tick, double ma) {
  meridian::msg::DriveCommand d;
  d.antenna("sim40");
  d.tick(tick);
  d.valve_ma()[0] = ma;
  d.valve_ma()[1] = -ma;
  d.brake_release()[0] = true;
  d.enable()[0] = true;
  return d;
}
}  // namespace

TEST(GatewayCore, ForwardsTheDriveAnsweringTheNewestFrame) {
  meridian::hw::ToHardware out;
  EXPECT_EQ(mg::to_hardware(drive(41, 2.5), params(), 41, true, out), "");
  ASSERT_TRUE(out.has_drive());
  EXPECT_EQ(out.drive().answers_tick(), 41u);
  EXPECT_EQ(out.drive().axis(0).valve_ma(), 2.5);
  EXPECT_EQ(out.drive().axis(1).valve_ma(), -2.5);
  EXPECT_TRUE(out.drive().axis(0).brake_release());
  EXPECT_FALSE(out.drive().axis(1).enable());
  // One tick late is still the drive for the period the hardware is in (real time, slow network).
  EXPECT_EQ(mg::to_hardware(drive(40, 2.5), params(), 41, true, out), "");
}

TEST(GatewayCore, RefusesStaleFutureForeignAndNonFinite) {
  meridian::hw::ToHardware out;
  EXPECT_NE(mg::to_hardware(drive(39, 1.0), params(), 41, true, out).find("stale"), std::string::npos);
  EXPECT_NE(mg::to_hardware(drive(42, 1.0), params(), 41, true, out).find("not yet framed"),
            std::string::npos);
  EXPECT_NE(mg::to_hardware(drive(41, NAN), params(), 41, true, out).find("non-finite"), std::string::npos);
  EXPECT_NE(mg::to_hardware(drive(41, INFINITY), params(), 41, true, out).find("non-finite"),
            std::string::npos);
  EXPECT_NE(mg::to_hardware(drive(41, 16.0), params(), 41, true, out).find("beyond"), std::string::npos);
  EXPECT_NE(mg::to_hardware(drive(41, 1.0), params(), 41, false, out).find("no hardware frame"),
            std::string::npos);
  auto other = drive(41, 1.0);
  other.antenna("other");
  EXPECT_NE(mg::to_hardware(other, params(), 41, true, out).find("antenna"), std::string::npos);
}

TEST(GatewayCore, EncoderMarksNonFiniteAxesUnavailable) {
  meridian::hw::Frame f;
  f.set_tick(7);
  f.set_tai_ns(123);
  f.add_axis()->set_encoder_rad(0.5);
  f.mutable_axis(0)->set_tach_v(10.0);
  f.add_axis()->set_encoder_rad(NAN);
  meridian::msg::Encoder e;
  mg::to_encoder(f, params(), true, 1, e);
  EXPECT_TRUE(e.axis()[0].available());
  EXPECT_NEAR(e.axis()[0].rate_rad_s(), 0.1, 1e-12);  // 10 V over 100 V/(rad/s)
  EXPECT_FALSE(e.axis()[1].available());
  mg::to_encoder(f, params(), false, 2, e);
  EXPECT_FALSE(e.axis()[0].available());
  EXPECT_EQ(e.tick(), 7u);
}
