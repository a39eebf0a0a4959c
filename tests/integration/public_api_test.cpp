// The public API from outside: Meridian installed to a prefix (cmake --install), the example project
// examples/telemetry_subscriber configured with find_package(Meridian) against that prefix only, built,
// and run against a real-time station.
#include "harness.hpp"

namespace {
const std::string kBuild = MERIDIAN_BUILD_DIR;
}

TEST(PublicApi, AnOutsideProjectBuildsAgainstTheInstalledTreeAndReadsAStation) {
  if (std::string(MERIDIAN_SANITIZED) != "")
    GTEST_SKIP() << "an instrumented build's library needs the sanitizer's runtime the example does not link";
  LocalStation station("public-api");
  const fs::path prefix = station.dir / "install";
  const CmdResult inst = run("cmake --install " + kBuild + " --prefix " + prefix.string());
  ASSERT_EQ(inst.rc, 0) << inst.out;
  for (const char* f :
       {"lib/cmake/Meridian/MeridianConfig.cmake", "share/meridian/profiles/meridian.xml",
        "share/meridian/idl/servo.idl", "include/meridian/idl/servo.h", "include/meridian/dds/catalogue.hpp"})
    EXPECT_TRUE(fs::exists(prefix / f)) << f;
  const fs::path ex = station.dir / "example";
  const CmdResult conf = run("cmake -S " + kSrc + "/examples/telemetry_subscriber -B " + ex.string() +
                             " -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=" + prefix.string());
  ASSERT_EQ(conf.rc, 0) << conf.out;
  const CmdResult build = run("cmake --build " + ex.string() + " -j2");
  ASSERT_EQ(build.rc, 0) << build.out;

  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  station.start("meridian-sim", {"--clock", "real", "--port", port});
  station.start("meridian-gateway", {"--port", port});
  station.start("meridian-servo", {"--clock", "real"});
  const CmdResult sub = run((ex / "telemetry_subscriber").string() + " --domain " + station.domain() +
                            " --count 10 --timeout 30");
  ASSERT_EQ(sub.rc, 0) << sub.out;
  EXPECT_GE(count_of(sub.out, " status sim40 tick "), 10u) << sub.out;
  EXPECT_GE(count_of(sub.out, " encoder sim40 tick "), 10u) << sub.out;
  EXPECT_NE(sub.out.find("Z status sim40"), std::string::npos) << sub.out;  // UTC from the TAI stamps
}
