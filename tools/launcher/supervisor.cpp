#include "supervisor.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "config/station.hpp"

namespace meridian::launcher {

const meridian::config::Host& pick_host(const meridian::config::Station& station, const std::string& wanted,
                                        const std::vector<std::string>& local_addresses,
                                        const std::string& hostname) {
  if (station.host_size() == 0)
    throw std::runtime_error("the station file declares no hosts (host { name address }) and no placements");
  std::string names;
  for (const auto& h : station.host())
    names += (names.empty() ? "" : ", ") + h.name() + " (" + h.address() + ")";
  if (!wanted.empty()) {
    if (const auto* h = meridian::config::find_host(station, wanted)) return *h;
    throw std::runtime_error("--host " + wanted + ": the station file's hosts are " + names);
  }
  for (const auto& h : station.host())
    if (std::find(local_addresses.begin(), local_addresses.end(), h.address()) != local_addresses.end())
      return h;
  for (const auto& h : station.host())
    if (h.name() == hostname) return h;
  std::string mine;
  for (const auto& a : local_addresses) mine += (mine.empty() ? "" : ", ") + a;
  throw std::runtime_error("this machine (" + hostname + ": " + mine +
                           ") is none of the station file's hosts (" + names + "): say which with --host");
}

std::vector<std::string> local_ipv4_addresses() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (const ifaddrs* i = list; i; i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET) continue;
    char buf[INET_ADDRSTRLEN];
    const auto* sin = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
    if (inet_ntop(AF_INET, &sin->sin_addr, buf, sizeof buf)) out.emplace_back(buf);
  }
  freeifaddrs(list);
  return out;
}

std::vector<Planned> plan_host(const meridian::config::Station& station, const std::string& host,
                               const std::string& station_path, unsigned domain) {
  // The loops that keep station time take --clock (sim: lockstep); a deployed station runs in real time.
  static const char* const kClocked[] = {"meridian-sim",       "meridian-servo",   "meridian-pointing",
                                         "meridian-autotrack", "meridian-augment", "meridian-monitor"};
  std::vector<Planned> out;
  for (const char* process : meridian::config::kStationProcesses) {
    for (const auto& pl : station.placement()) {
      if (pl.process() != process || pl.host() != host) continue;
      Planned p;
      p.process = process;
      p.args = {"--station", station_path, "--domain", std::to_string(domain)};
      if (std::find_if(std::begin(kClocked), std::end(kClocked),
                       [&](const char* c) { return pl.process() == c; }) != std::end(kClocked)) {
        p.args.push_back("--clock");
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

void RestartPolicy::reset() {
  exits_.clear();
  delay_ = 0;
  looping_ = false;
}

}  // namespace meridian::launcher
