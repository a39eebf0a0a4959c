// meridian-scenario: runs a scripted scenario (idl/scenario.proto) with every process it needs as a real
// process on a DDS domain of its own, records what happened and writes DIR/summary.json.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>

#include "config/text_proto.hpp"
#include "launch/launcher.hpp"
#include "node/cli.hpp"
#include "node/stop.hpp"
#include "plan.hpp"
#include "report.hpp"
#include "runner.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// The comparison: every mode with the receiver noise and without it, one run each on its own domain.
int compare(const meridian::scenario::Plan& plan, const std::string& scenario_path,
            const std::string& out_dir, const std::string& clock) {
  const fs::path bin = fs::canonical("/proc/self/exe").parent_path();
  std::vector<meridian::scenario::ModeRuns> runs;
  for (const auto& m : plan.compare_modes) {
    meridian::scenario::ModeRuns r;
    r.mode = m;
    for (const bool noiseless : {false, true}) {
      const std::string sub = m + (noiseless ? "-noiseless" : "");
      meridian::launch::ProcessSpec ps;
      ps.name = "meridian-scenario " + sub;
      ps.argv = {(bin / "meridian-scenario").string(),
                 fs::absolute(scenario_path).string(),
                 "--out",
                 (fs::path(out_dir) / sub).string(),
                 "--track-mode",
                 m};
      if (noiseless) ps.argv.insert(ps.argv.end(), {"--receiver-noise-mrad", "0"});
      if (!clock.empty()) ps.argv.insert(ps.argv.end(), {"--clock", clock});
      ps.log = fs::path(out_dir) / (sub + ".log");
      spdlog::info("compare: {} {}", m, noiseless ? "without receiver noise" : "with receiver noise");
      meridian::launch::Process run(ps);
      run.start();
      while (run.alive()) {
        if (meridian::node::stop_requested()) return 130;
        meridian::node::sleep_for(std::chrono::milliseconds(50));
      }
      if (!run.exit() || !run.exit()->exited || run.exit()->code != 0)
        throw std::runtime_error("compare run " + sub + " failed (" +
                                 (run.exit() ? run.exit()->text() : "?") + "); see " + ps.log.string());
      std::ifstream in(fs::path(out_dir) / sub / "summary.json");
      (noiseless ? r.noiseless : r.measured) = json::parse(in);
    }
    runs.push_back(r);
  }
  const json cmp = meridian::scenario::compare_summary(plan, runs, out_dir);
  std::ofstream(fs::path(out_dir) / "summary.json") << cmp.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"meridian-scenario: run a scripted scenario over real processes"};
  std::string scenario_path, track_mode;
  meridian::scenario::RunOptions opt;
  app.add_option("scenario", scenario_path, "scenario file (deploy/scenarios/*.pbtxt)")->required();
  app.add_option("--out", opt.out_dir, "output folder")->required();
  app.add_option("--domain", opt.domain, "DDS domain (default: a free one from the allocator)")
      ->check(CLI::Range(0, 232));
  app.add_option("--track-mode", track_mode,
                 "the mode timeline entries \"TRACK\" stand for (compare_modes runs)")
      ->check(CLI::IsMember({"AUTOTRACK", "PROGRAM", "AUGMENT", "AUGMENT_ESTIMATOR"}));
  app.add_flag("!--no-record", opt.record, "no meridian-recorder (no DIR/recording/*.mcap)");
  std::string clock;
  app.add_option("--clock", clock, "run the scenario in this clock instead of its own")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--console", opt.console_port,
                 "also start the operator console (meridian-web) on 127.0.0.1 at this port (0: any free one)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--receiver-noise-mrad", opt.noise_override_mrad,
                 "overrides the receiver noise (compare_modes runs)")
      ->check(CLI::Range(0.0, 1000.0));
  if (const int rc = meridian::node::parse_command_line(app, argc, argv); rc >= 0) return rc;
  meridian::node::install_stop();
  try {
    auto plan = meridian::scenario::load_plan(scenario_path, track_mode);
    if (!clock.empty()) plan.lockstep = clock == "lockstep";
    fs::create_directories(opt.out_dir);
    if (!plan.compare_modes.empty() && track_mode.empty())
      return compare(plan, scenario_path, opt.out_dir, clock);
    json summary;
    return static_cast<int>(meridian::scenario::run(plan, opt, summary));
  } catch (const std::exception& e) {
    spdlog::error("meridian-scenario: {}", e.what());
    return 1;
  }
}
