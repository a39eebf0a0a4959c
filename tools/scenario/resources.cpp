#include "resources.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace meridian::scenario {

std::optional<ProcSample> sample_process(pid_t pid) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path("/proc") / std::to_string(pid);
  std::ifstream status(dir / "status");
  if (!status) return std::nullopt;
  ProcSample s;
  bool have_rss = false;
  for (std::string line; std::getline(status, line);) {
    std::istringstream in(line);
    std::string key;
    in >> key;
    if (key == "VmRSS:") have_rss = static_cast<bool>(in >> s.rss_kb);
    if (key == "Threads:") in >> s.threads;
    if (key == "State:") {
      std::string state;
      in >> state;
      if (state == "Z") return std::nullopt;  // ended, not yet reaped
    }
  }
  if (!have_rss) return std::nullopt;
  std::error_code ec;
  for (auto it = fs::directory_iterator(dir / "fd", ec); !ec && it != fs::directory_iterator();
       it.increment(ec))
    ++s.fds;
  // /proc/PID/stat: utime and stime are fields 14 and 15, counted after the command's closing parenthesis
  // (a command may contain spaces).
  std::ifstream stat(dir / "stat");
  const std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close != std::string::npos) {
    std::istringstream in(text.substr(close + 2));
    std::string field;
    double utime = 0, stime = 0;
    for (int k = 3; k <= 15 && in >> field; ++k) {
      if (k == 14) utime = std::stod(field);
      if (k == 15) stime = std::stod(field);
    }
    s.cpu_s = (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
  }
  return s;
}

ResourceLog::ResourceLog(std::ostream& csv) : csv_(csv) {
  csv_ << "sim_s,process,pid,rss_kb,threads,fds,cpu_s\n";
}

void ResourceLog::add(double sim_s, const std::string& process, pid_t pid, const ProcSample& s) {
  csv_ << sim_s << ',' << process << ',' << pid << ',' << s.rss_kb << ',' << s.threads << ',' << s.fds << ','
       << s.cpu_s << '\n';
  const auto key = std::make_pair(process, pid);
  auto it = index_.find(key);
  if (it == index_.end()) {
    it = index_.emplace(key, instances_.size()).first;
    Instance i;
    i.process = process;
    i.pid = pid;
    i.first_s = sim_s;
    i.first = i.max = s;
    instances_.push_back(i);
  }
  auto& i = instances_[it->second];
  i.last_s = sim_s;
  i.last = s;
  i.max.rss_kb = std::max(i.max.rss_kb, s.rss_kb);
  i.max.threads = std::max(i.max.threads, s.threads);
  i.max.fds = std::max(i.max.fds, s.fds);
  ++i.samples;
}

nlohmann::json ResourceLog::summary() const {
  auto out = nlohmann::json::array();
  for (const auto& i : instances_) {
    out.push_back({{"process", i.process},
                   {"pid", i.pid},
                   {"first_s", i.first_s},
                   {"last_s", i.last_s},
                   {"samples", i.samples},
                   {"rss_kb", {i.first.rss_kb, i.last.rss_kb, i.max.rss_kb}},
                   {"threads", {i.first.threads, i.last.threads, i.max.threads}},
                   {"fds", {i.first.fds, i.last.fds, i.max.fds}},
                   {"cpu_s", i.last.cpu_s}});
  }
  return out;
}

}  // namespace meridian::scenario
