// The readiness run's procedure as a pure state machine: frames in, asks and a report out.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "readiness.hpp"

namespace {

using namespace meridian::monitor;

meridian::config::Station station() {
  meridian::config::Station s;
  s.mutable_plant();  // nominal plant: supply 13.8 MPa on both axes, no boresight tower
  return s;
}

/// A frame at t seconds: the axes at rest, in the mode given, each axis's supply pressure P1 as given.
FrameSample frame(double t_s, SeenMode mode, double p1_1, double p1_2) {
  FrameSample f;
  f.t = static_cast<TaiNs>(t_s * 1e9);
  f.mode = mode;
  f.channel["p1_1"] = p1_1;
  f.channel["p1_2"] = p1_2;
  return f;
}

const nlohmann::json* test_of(const nlohmann::json& rep, int axis) {
  for (const auto& t : rep["tests"])
    if (t["test"] == "hydraulic supply when the run stopped" && t["axis"] == axis) return &t;
  return nullptr;
}

/// Every test of the report but the supply pressure at the stop is listed as not measured.
void expect_nothing_measured(const nlohmann::json& rep) {
  std::size_t listed = 0;
  for (const auto& t : rep["tests"]) {
    if (t["test"] == "hydraulic supply when the run stopped") continue;
    ++listed;
    if (t["section"] == "2.7") {  // this station has no boresight tower: never judged
      EXPECT_EQ(t["verdict"], "NOT_JUDGED") << t.dump();
      continue;
    }
    EXPECT_EQ(t["verdict"], "NOT_MEASURED") << t.dump();
    EXPECT_NE(t["why"].get<std::string>().find("the run stopped before"), std::string::npos) << t.dump();
  }
  // Per axis 2.3, 2.4, 2.9, 2.7, 2.5, 2.6, the brake hold, 2.8, 2.10 and 2.11; 2.1/2.2 and the oil cooler
  // for the station.
  EXPECT_EQ(listed, 2u * 10u + 2u) << rep.dump(1);
}

TEST(ReadinessRun, ARunStoppedEarlyNamesAPumpThatLostItsPressureFromP1) {
  const double nominal = meridian::config::plant_axis(station(), 1).supply_pressure_pa();
  ReadinessRun run(station());
  run.start(0);
  // Two seconds at rest, axis 2's pump down to 70 % for the last of them (one frame a transient of the
  // drive's stop that the median passes over), then the run is stopped.
  double t = 0;
  for (; t < 1.0; t += 0.05) run.frame(frame(t, SeenMode::kStandby, nominal, nominal));
  for (; t < 2.0; t += 0.05) run.frame(frame(t, SeenMode::kStandby, nominal, 0.7 * nominal));
  run.frame(frame(t, SeenMode::kStandby, nominal, 0.2 * nominal));
  run.abort("the servo left MANUAL_RATE for STANDBY during the run");
  ASSERT_TRUE(run.done());
  const auto& rep = run.report();
  EXPECT_EQ(rep["verdict"], "NOT_READY");
  expect_nothing_measured(rep);
  const auto* a2 = test_of(rep, 2);
  ASSERT_TRUE(a2) << rep.dump(1);
  EXPECT_EQ((*a2)["verdict"], "FAIL");
  EXPECT_NEAR((*a2)["quantities"]["supply_pressure_pa"].get<double>(), 0.7 * nominal, 1.0);
  const auto* a1 = test_of(rep, 1);
  ASSERT_TRUE(a1) << rep.dump(1);
  EXPECT_EQ((*a1)["verdict"], "PASS");
  ASSERT_EQ(rep["diagnosis"].size(), 1u) << rep["diagnosis"].dump(1);
  EXPECT_EQ(rep["diagnosis"][0]["component"], "hydraulic_pump");
  EXPECT_EQ(rep["diagnosis"][0]["axis"], 2);
  EXPECT_NE(rep["diagnosis"][0]["evidence"].get<std::string>().find("x0.70"), std::string::npos)
      << rep["diagnosis"][0]["evidence"];
  const std::string message = rep["message"];
  EXPECT_EQ(message.rfind("NOT_READY: the readiness run stopped: the servo left", 0), 0u) << message;
  EXPECT_NE(message.find("axis 2: the pump does not deliver its pressure"), std::string::npos) << message;
}

TEST(ReadinessRun, ARunStoppedBeforeAnyFrameOrWithoutPressuresHasNoFigure) {
  ReadinessRun early(station());
  early.start(0);
  early.abort("the servo did not enter MANUAL_RATE within 5 s");
  expect_nothing_measured(early.report());
  EXPECT_FALSE(test_of(early.report(), 1));
  EXPECT_TRUE(early.report()["diagnosis"].empty());
  // Frames whose pressures are not finite (a transducer's NaN) are no reading.
  ReadinessRun blind(station());
  blind.start(0);
  for (double t = 0; t < 1.0; t += 0.05) blind.frame(frame(t, SeenMode::kStandby, NAN, INFINITY));
  blind.abort("stopped");
  expect_nothing_measured(blind.report());
  EXPECT_FALSE(test_of(blind.report(), 1));
  EXPECT_FALSE(test_of(blind.report(), 2));
  EXPECT_EQ(blind.report()["verdict"], "NOT_READY");
}

}  // namespace
