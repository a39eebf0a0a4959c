// A process stopped or starved whole for longer than its DDS participant's lease starts afresh.
#include "node/freeze_watch.hpp"

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <cstring>

#include "node/stop.hpp"

namespace meridian::node {

namespace {
constexpr auto kLook = std::chrono::milliseconds(200);

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

bool supervised() {
  const char* v = std::getenv("MERIDIAN_SUPERVISED");
  if (!v || !*v || std::strcmp(v, "0") == 0) return false;
  if (std::strcmp(v, "1") == 0) return true;
  spdlog::warn(
      "MERIDIAN_SUPERVISED is '{}': only 1 (a supervisor restarts this process) and 0 mean anything; "
      "taken as 0",
      v);
  return false;
}

FreezeWatch::FreezeWatch(std::string binary, double threshold_s, bool restart)
    : binary_(std::move(binary)), threshold_s_(threshold_s), restart_(restart) {
  if (threshold_s_ > 0.0) thread_ = std::thread([this] { run(); });
}

FreezeWatch::~FreezeWatch() {
  done_ = true;
  if (thread_.joinable()) thread_.join();
}

void FreezeWatch::run() {
  GapJudge judge(std::chrono::duration<double>(kLook).count(), threshold_s_);
  judge.look(now_s());
  // Short sleeps, so that the destructor's join waits at most one of them.
  while (!done_ && !stop_requested()) {
    std::this_thread::sleep_for(kLook);
    const double gap = judge.look(now_s());
    if (gap <= 0.0) continue;
    spdlog::error(
        "{}: did not run for {:.1f} s (stopped or starved), beyond its DDS lease less an announcement "
        "({:.1f} s): its peers may have dropped it while it kept them, and may never send it their samples "
        "again (docs/reliability.md); {}",
        binary_, gap, threshold_s_,
        restart_ ? fmt::format("stopping with exit {} to be started afresh by its supervisor", kExitRestart)
                 : std::string("restart it"));
    if (!restart_) continue;
    tripped_ = true;
    request_stop();
    return;
  }
}

}  // namespace meridian::node
