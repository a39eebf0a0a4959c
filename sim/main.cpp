// meridian-sim: the simulated antenna and receiver behind the hardware protocol.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "config/text_proto.hpp"
#include "dds/service.hpp"
#include "sim_node.hpp"

int main(int argc, char** argv) {
  CLI::App app{"meridian-sim: simulated antenna behind the hardware protocol"};
  std::string station_path;
  std::string clock = "sim";
  int domain = -1;
  int port = -1;
  std::vector<double> initial;
  meridian::sim::SimOptions opt;
  double rate_hz = 0.0;
  app.add_option("--station", station_path, "station file")->required();
  app.add_option("--clock", clock, "sim (lockstep, the sim is the time master) or real")
      ->check(CLI::IsMember({"sim", "real"}));
  app.add_option("--domain", domain, "DDS domain (default: the station file's)");
  app.add_option("--port", port, "TCP port (default: the station file's)");
  app.add_option("--initial-deg", initial, "initial axis angles, degrees")->expected(2);
  app.add_option("--duration", opt.duration_s, "sim seconds to run (0: until stopped)");
  app.add_option("--rate-hz", rate_hz, "tick rate (default: the station's servo rate)");
  app.add_option("--start-utc", opt.start_utc, "lockstep epoch, ISO 8601 UTC");
  app.add_flag("--wait-start", opt.wait_start, "hold at tick 0 until meridian/sim/command START");
  app.add_option("--stats", opt.stats_path, "write loop statistics (JSON) to this file at exit");
  app.add_option("--truth", opt.truth_path,
                 "true target (meridian.scenario.TruthSpec text) for tracking errors");
  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  try {
    const auto station = meridian::config::load_station(station_path);
    opt.lockstep = clock == "sim";
    opt.domain = domain >= 0 ? static_cast<std::uint32_t>(domain) : station.station.dds().domain();
    opt.port =
        static_cast<std::uint16_t>(port > 0 ? port : static_cast<int>(station.station.hardware().port()));
    opt.host = station.station.hardware().host();
    opt.period_s = 1.0 / (rate_hz > 0 ? rate_hz : station.station.servo().rate_hz());
    if (initial.size() == 2) {
      opt.initial_deg[0] = initial[0];
      opt.initial_deg[1] = initial[1];
    }
    meridian::sim::SimNode node(station, opt);
    spdlog::info("meridian-sim: {} on {}:{} domain {} {} at {} Hz", station.station.name(), opt.host,
                 opt.port, opt.domain, opt.lockstep ? "lockstep" : "real time", 1.0 / opt.period_s);
    return node.run();
  } catch (const std::exception& e) {
    spdlog::error("meridian-sim: {}", e.what());
    return 1;
  }
}
