// meridian-pointing: the antenna position program (1972 report, section 3.2) between the predict service
// and the servo.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "dds/service.hpp"
#include "pointing_node.hpp"

int main(int argc, char** argv) {
  CLI::App app{"meridian-pointing: pass plans and axis commands from predict tables"};
  std::string station_path;
  std::string clock = "sim";
  int domain = -1;
  meridian::pointing::PointingNodeOptions opt;
  app.add_option("--station", station_path, "station file")->required();
  app.add_option("--clock", clock, "sim (lockstep on meridian/clock) or real")
      ->check(CLI::IsMember({"sim", "real"}));
  app.add_option("--domain", domain, "DDS domain (default: the station file's)");
  app.add_option("--rate-hz", opt.rate_hz, "command rate (default: the station's servo rate)");
  app.add_option("--stats", opt.stats_path, "write loop statistics (JSON) to this file at exit");
  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  try {
    const auto station = meridian::config::load_station(station_path);
    opt.lockstep = clock == "sim";
    opt.domain = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
    meridian::pointing::PointingNode node(station, opt);
    spdlog::info("meridian-pointing: {} domain {} {}", station.station.name(), opt.domain,
                 opt.lockstep ? "lockstep" : "real time");
    return node.run();
  } catch (const std::exception& e) {
    spdlog::error("meridian-pointing: {}", e.what());
    return 1;
  }
}
