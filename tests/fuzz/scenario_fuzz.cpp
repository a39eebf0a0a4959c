// Fuzz target: scenario files (tools/scenario/plan). Any text loads or is refused with a ConfigError that
// names the file; a loaded plan is within the bounds the loader promises. The text is written to a
// folder of the run's own that links the repository's deploy/ and the scenarios' data/, so that the
// shipped scenarios (the seeds) find their station files and element sets as they do in deploy/.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "config/text_proto.hpp"
#include "plan.hpp"

namespace fs = std::filesystem;

namespace {
const fs::path& folder() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("meridian-scenario-fuzz." + std::to_string(::getpid()));
    fs::create_directories(d);
    std::error_code ec;
    fs::create_directory_symlink(fs::path(MERIDIAN_SOURCE_DIR) / "deploy", d / "deploy", ec);
    fs::create_directory_symlink(fs::path(MERIDIAN_SOURCE_DIR) / "deploy/scenarios/data", d / "data", ec);
    std::atexit([] {
      std::error_code e;
      fs::remove_all(fs::temp_directory_path() / ("meridian-scenario-fuzz." + std::to_string(::getpid())), e);
    });
    return d;
  }();
  return dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path p = folder() / "fuzz.pbtxt";
  {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const auto plan = meridian::scenario::load_plan(p.string());
    const double d = plan.scenario.duration_s();
    if (!(d > 0 && d <= 7 * 86400.0)) __builtin_trap();
    for (std::size_t i = 1; i < plan.timeline.size(); ++i)
      if (plan.timeline[i].at_s < plan.timeline[i - 1].at_s) __builtin_trap();
    for (const auto& e : plan.timeline)
      if (!std::isfinite(e.at_s)) __builtin_trap();
  } catch (const meridian::config::ConfigError& e) {
    if (std::string(e.what()).find("fuzz.pbtxt") == std::string::npos) __builtin_trap();
  }
  return 0;
}
