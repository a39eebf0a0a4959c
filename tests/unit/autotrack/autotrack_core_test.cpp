// Error voltages to angles, validity, and the acquisition sequence.
#include "autotrack_core.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ma = meridian::autotrack;

TEST(Autotrack, VoltsToAnglesThroughTheErrorSensitivity) {
  ma::AutotrackParams p;  // 500 V/rad = 0.5 V/mrad, AGC threshold 6.5 V
  const auto t = ma::convert(p, {0.25, -0.5, 8.0, true}, 60 * M_PI / 180);
  ASSERT_TRUE(t.valid);
  EXPECT_NEAR(t.sky_rad[0], 0.5e-3, 1e-12);
  EXPECT_NEAR(t.sky_rad[1], -1e-3, 1e-12);
  // Axis 1 moves the beam by cos(axis 2) of its angle: twice the sky error at 60 deg.
  EXPECT_NEAR(t.axis_rad[0], 1e-3, 1e-12);
  EXPECT_NEAR(t.axis_rad[1], -1e-3, 1e-12);
}

TEST(Autotrack, InvalidWithoutLockLowAgcSaturationOrNonFinite) {
  ma::AutotrackParams p;
  EXPECT_EQ(ma::convert(p, {0.1, 0.1, 8.0, true}, 0.5).cause, ma::TrackCause::kValid);
  EXPECT_EQ(ma::convert(p, {0.1, 0.1, 8.0, false}, 0.5).cause, ma::TrackCause::kNoLock);
  EXPECT_EQ(ma::convert(p, {0.1, 0.1, 6.0, true}, 0.5).cause, ma::TrackCause::kLowAgc);
  EXPECT_EQ(ma::convert(p, {10.0, 0.1, 8.0, true}, 0.5).cause, ma::TrackCause::kSaturated);
  EXPECT_FALSE(ma::convert(p, {10.0, 0.1, 8.0, true}, 0.5).valid);
  const auto n = ma::convert(p, {NAN, 0.1, 8.0, true}, 0.5);
  EXPECT_FALSE(n.valid);
  EXPECT_EQ(n.cause, ma::TrackCause::kNonFinite);
  EXPECT_STREQ(ma::cause_text(n.cause), "non-finite receiver sample");
}

TEST(Acquisition, ScansUntilThreeValidSamplesThenSwitches) {
  ma::Acquisition a;
  EXPECT_NE(a.start(0, ma::ThenMode::kAugment, 0.0), "");  // a scan needs a duration
  ASSERT_EQ(a.start(0, ma::ThenMode::kAugment, 60.0), "");
  const ma::Track none;
  ma::Track ok;
  ok.valid = true;
  auto s = a.step(0, none);
  EXPECT_TRUE(s.program && s.scan_start);
  EXPECT_EQ(a.phase(), ma::Phase::kScanning);
  EXPECT_EQ(a.step(1, ok).mode, std::nullopt);
  EXPECT_EQ(a.step(2, none).mode, std::nullopt);  // a lone valid sample is not a signal
  EXPECT_EQ(a.step(3, ok).mode, std::nullopt);
  EXPECT_EQ(a.step(4, ok).mode, std::nullopt);
  s = a.step(5, ok);
  EXPECT_EQ(s.mode, ma::ThenMode::kAugment);
  EXPECT_TRUE(s.scan_stop);
  EXPECT_EQ(a.phase(), ma::Phase::kAcquired);
}

TEST(Acquisition, FailsAfterTheWholeScanWithoutSignal) {
  ma::Acquisition a;
  ASSERT_EQ(a.start(0, ma::ThenMode::kAutotrack, 10.0), "");
  a.step(0, {});
  a.step(5'000'000'000LL, {});
  const auto s = a.step(12'000'000'000LL, {});
  EXPECT_TRUE(s.scan_stop);
  EXPECT_EQ(a.phase(), ma::Phase::kFailed);
}
