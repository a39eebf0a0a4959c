#include "supervisor.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "config/deployment.hpp"
#include "config/station.hpp"
#include "dds/catalogue.hpp"

namespace meridian::launcher {

std::vector<Planned> plan_host(const meridian::config::Station& station, const std::string& host,
                               const std::string& station_path, unsigned domain) {
  // The loops that keep station time take --clock (sim: lockstep); a deployed station runs in real time.
  static const char* const kClocked[] = {"meridian-sim",       "meridian-servo",   "meridian-pointing",
                                         "meridian-autotrack", "meridian-augment", "meridian-monitor"};
  std::vector<Planned> out;
  // The host's discovery server first: the others are its clients.
  if (meridian::config::discovery_server_on(station, host))
    out.push_back({"meridian-discovery",
                   {"--station", station_path, "--domain", std::to_string(domain), "--host", host},
                   ""});
  std::vector<std::string> antennas{""};
  for (const auto& a : station.antenna()) antennas.push_back(a.name());
  for (const char* process : meridian::config::kStationProcesses) {
    for (const auto& antenna : antennas)
      for (const auto& pl : station.placement()) {
        if (pl.process() != process || pl.host() != host || pl.antenna() != antenna) continue;
        Planned p;
        p.process = process;
        p.antenna = pl.antenna();
        p.args = {"--station", station_path, "--domain", std::to_string(domain), "--host", host};
        if (!p.antenna.empty()) {
          p.args.push_back("--antenna");
          p.args.push_back(p.antenna);
        }
        if (std::find_if(std::begin(kClocked), std::end(kClocked),
                         [&](const char* c) { return pl.process() == c; }) != std::end(kClocked)) {
          p.args.push_back("--clock");
          p.args.push_back("real");
        }
        // The gateway believes no frame that claims lockstep: a deployed station's hardware is real time.
        if (pl.process() == std::string("meridian-gateway")) {
          p.args.push_back("--hardware-clock");
          p.args.push_back("real");
        }
        p.args.insert(p.args.end(), pl.arg().begin(), pl.arg().end());
        out.push_back(std::move(p));
      }
  }
  return out;
}

std::optional<double> RestartPolicy::ended(double started, double now) {
  exits_.push_back(now);
  const double window = s_.crash_loop_window_s();
  exits_.erase(std::remove_if(exits_.begin(), exits_.end(), [&](double t) { return t < now - window; }),
               exits_.end());
  if (exits_.size() >= s_.crash_loop_exits()) {
    looping_ = true;
    return std::nullopt;
  }
  // A process that ran for a whole window before it ended starts the back-off again.
  if (now - started >= window || delay_ == 0) {
    delay_ = s_.restart_min_s();
  } else {
    delay_ = std::min(2.0 * delay_, s_.restart_max_s());
  }
  return now + delay_;
}

std::string RestartPolicy::why() const {
  char buf[120];
  std::snprintf(buf, sizeof buf, "%zu exits within %.0f s", exits_.size(), s_.crash_loop_window_s());
  return buf;
}

std::vector<std::string> unmatched_inputs(const std::string& service, const std::vector<std::string>& inputs,
                                          const std::vector<std::string>& live_writers) {
  namespace md = meridian::dds;
  auto bit = [](const std::string& binary) -> md::ProcessSet {
    const auto* p = md::find_process(binary);
    return p ? md::ProcessSet{1} << static_cast<unsigned>(p->id) : 0;
  };
  const md::ProcessSet me = bit(service) & md::proc::Services;
  md::ProcessSet writers = 0;
  for (const auto& w : live_writers) writers |= bit(w) & md::proc::Services;
  std::vector<std::string> out;
  if (!me) return out;
  for (const auto& t : md::topics()) {
    if (t.qos != md::QosClass::kControl && t.qos != md::QosClass::kTelemetry) continue;
    if (t.id == md::TopicId::kClock || !(t.readers & me) || !(t.writers & writers)) continue;
    if (std::find(inputs.begin(), inputs.end(), t.name) == inputs.end()) out.emplace_back(t.name);
  }
  return out;
}

bool StartRepair::judge(double now, bool lacking) {
  if (!lacking) {
    since_.reset();
    done_ = 0;
    return false;
  }
  if (!since_) since_ = now;
  if (done_ >= tries_ || now - *since_ < after_) return false;
  ++done_;
  since_.reset();
  return true;
}

void RestartPolicy::reset() {
  exits_.clear();
  delay_ = 0;
  looping_ = false;
}

}  // namespace meridian::launcher
