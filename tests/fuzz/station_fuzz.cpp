// Fuzz target: station files. Any text either loads or is refused with a ConfigError naming file:line:col;
// nothing else may escape, crash or hang; every antenna of a station that loads has a whole view.
#include <cstdint>
#include <string>
#include <vector>

#include "config/station.hpp"
#include "config/text_proto.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto s = meridian::config::parse_station_text("fuzz.pbtxt", text);
    // Each antenna's view of a station that loads is itself a station of one antenna.
    for (const auto& name : meridian::config::antenna_names(s)) {
      const auto view = meridian::config::antenna_view(s, name);
      if (view.name() != name || view.antenna_size() != 0 || view.mount().axis_size() != 2) __builtin_trap();
      (void)meridian::config::axis_limits_rad(view, 0);
      (void)meridian::config::axis_limits_rad(view, 1);
    }
  } catch (const meridian::config::ConfigError& e) {
    const std::string what = e.what();
    if (what.rfind("fuzz.pbtxt:", 0) != 0) __builtin_trap();  // every refusal names the place
  }
  return 0;
}
