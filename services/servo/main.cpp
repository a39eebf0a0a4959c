// meridian-servo: the 20 Hz servo with the 1972 digital compensation.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "config/text_proto.hpp"
#include "dds/service.hpp"
#include "servo_node.hpp"

int main(int argc, char** argv) {
  CLI::App app{"meridian-servo: position loop, modes and safety"};
  std::string station_path;
  std::string clock = "sim";
  int domain = -1;
  meridian::servo::ServoNodeOptions opt;
  app.add_option("--station", station_path, "station file")->required();
  app.add_option("--clock", clock, "sim (lockstep on meridian/clock) or real")
      ->check(CLI::IsMember({"sim", "real"}));
  app.add_option("--domain", domain, "DDS domain (default: the station file's)");
  app.add_option("--rate-hz", opt.rate_hz, "servo rate (default: the station's)");
  std::string ff;
  app.add_option("--feed-forward", ff, "on or off: overrides the station's rate/acceleration feed-forward")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--stats", opt.stats_path, "write loop statistics (JSON) to this file at exit");
  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  try {
    const auto station = meridian::config::load_station(station_path);
    opt.lockstep = clock == "sim";
    if (!ff.empty()) opt.feed_forward = ff == "on" ? 1 : 0;
    opt.domain = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
    meridian::servo::ServoNode node(station, opt);
    spdlog::info("meridian-servo: {} domain {} {}", station.station.name(), opt.domain,
                 opt.lockstep ? "lockstep" : "real time");
    return node.run();
  } catch (const std::exception& e) {
    spdlog::error("meridian-servo: {}", e.what());
    return 1;
  }
}
