// Shared helpers of the integration tests: run a command, run a scenario, read its CSVs, spawn processes.
#pragma once
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kDeg = M_PI / 180;
const std::string kBin = MERIDIAN_BIN_DIR;
const std::string kSrc = MERIDIAN_SOURCE_DIR;

struct CmdResult {
  int rc = -1;
  std::string out;
};

inline CmdResult run(const std::string& command) {
  CmdResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline fs::path out_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("meridian-it-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

inline json scenario(const std::string& file, int domain, const fs::path& out) {
  const CmdResult r = run(kBin + "/meridian-scenario " + file + " --out " + out.string() + " --domain " +
                          std::to_string(domain));
  EXPECT_EQ(r.rc, 0) << r.out;
  std::ifstream in(out / "summary.json");
  if (!in) return json::object();
  return json::parse(in);
}

inline const json* segment(const json& summary, const std::string& label) {
  for (const auto& s : summary["segments"]) {
    if (s["label"] == label) return &s;
  }
  return nullptr;
}

inline std::vector<std::vector<std::string>> csv(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

inline std::uint16_t free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

inline pid_t spawn(const std::vector<std::string>& argv, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* f = fopen(log.c_str(), "w");
    if (f) {
      dup2(fileno(f), 1);
      dup2(fileno(f), 2);
    }
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  return pid;
}

inline void terminate(pid_t pid) {
  kill(pid, SIGTERM);
  for (int i = 0; i < 100; ++i) {
    if (waitpid(pid, nullptr, WNOHANG) == pid) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
}

/// A CSV with its header, cells by column name.
struct Csv {
  std::map<std::string, std::size_t> col;
  std::vector<std::vector<std::string>> rows;
  double num(std::size_t r, const std::string& c) const { return std::stod(rows[r][col.at(c)]); }
  const std::string& str(std::size_t r, const std::string& c) const { return rows[r][col.at(c)]; }
};

inline Csv read_csv(const fs::path& file) {
  Csv t;
  std::ifstream in(file);
  std::string header, name;
  std::getline(in, header);
  std::stringstream hs(header);
  for (std::size_t i = 0; std::getline(hs, name, ','); ++i) t.col[name] = i;
  t.rows = csv(file);
  return t;
}

/// A copy of a shipped scenario with the station path (and a data/ TLE) made absolute and lines appended.
inline fs::path variant(const std::string& shipped, const std::string& extra, const fs::path& dir) {
  std::ifstream in(kSrc + "/deploy/scenarios/" + shipped);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string key = "station: \"deploy/";
  text.replace(text.find(key), key.size(), "station: \"" + kSrc + "/deploy/");
  const std::string tle = "tle_file: \"data/";
  if (text.find(tle) != std::string::npos)
    text.replace(text.find(tle), tle.size(), "tle_file: \"" + kSrc + "/deploy/scenarios/data/");
  fs::create_directories(dir);
  const fs::path p = dir / shipped;
  std::ofstream(p) << text << extra;
  return p;
}

/// Two runs of one scenario agree tick by tick in `file` (rows keyed by their first column; a row one
/// recorder missed is skipped, not compared); at least `min_common` ticks are in both.
inline void expect_same_ticks(const fs::path& d1, const fs::path& d2, const std::string& file,
                              std::size_t min_common) {
  std::map<std::string, std::vector<std::string>> a, b;
  for (auto& r : csv(d1 / file)) a[r[0]] = r;
  for (auto& r : csv(d2 / file)) b[r[0]] = r;
  std::size_t common = 0;
  for (const auto& [tick, row] : a) {
    const auto it = b.find(tick);
    if (it == b.end()) continue;
    ++common;
    ASSERT_EQ(row, it->second) << file << " tick " << tick;
  }
  EXPECT_GE(common, min_common) << file;
}

}  // namespace
