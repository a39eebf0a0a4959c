// Participant start-up with and without DDS Security: the time to create a participant with a reader and
// a writer of the state class, and the time until two fresh participants in this process have matched
// each other's endpoints (with security: the authentication handshake, the permission checks and the
// key exchange included). Prints one JSON object.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "dds/participant.hpp"
#include "node/cli.hpp"
#include "security/security.hpp"

namespace md = meridian::dds;
using clk = std::chrono::steady_clock;

namespace {
struct Stats {
  std::vector<double> v;
  double pct(double p) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
  }
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"participant_startup"};
  std::string profiles, security;
  int domain = 0, count = 10;
  app.add_option("--profiles", profiles)->required();
  app.add_option("--security", security, "a security directory (meridianctl security init); none: plain");
  app.add_option("--domain", domain)->required();
  app.add_option("--count", count)->check(CLI::Range(1, 1000));
  if (const int rc = meridian::node::parse_command_line(app, argc, argv); rc >= 0) return rc;
  Stats create, match;
  for (int i = 0; i < count; ++i) {
    const auto props = [&](const char* id) {
      return security.empty() ? md::Participant::Properties{}
                              : meridian::security::participant_properties(security, id);
    };
    const auto t0 = clk::now();
    auto a = std::make_unique<md::Participant>(profiles, static_cast<std::uint32_t>(domain), "bench-a", "",
                                               "", props("meridian-monitor"));
    auto ra = a->reader<md::topic::ServiceState>();
    auto wa = a->writer<md::topic::ServiceState>();
    const auto t1 = clk::now();
    auto b = std::make_unique<md::Participant>(profiles, static_cast<std::uint32_t>(domain), "bench-b", "",
                                               "", props("meridian-servo"));
    auto wb = b->writer<md::topic::ServiceState>();
    auto rb = b->reader<md::topic::ServiceState>();
    const auto t2 = clk::now();
    while (ra.matched() < 2 || wb.matched() < 2) {  // each side's own endpoint matches locally too
      if (clk::now() - t2 > std::chrono::seconds(30)) {
        std::fprintf(stderr, "participant_startup: no match within 30 s\n");
        return 1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    create.v.push_back(std::chrono::duration<double>(t1 - t0).count());
    match.v.push_back(std::chrono::duration<double>(clk::now() - t2).count());
  }
  std::printf(
      "{\"security\": %s, \"count\": %d, \"create_s\": {\"p50\": %.6f, \"max\": %.6f}, "
      "\"match_s\": {\"p50\": %.6f, \"max\": %.6f}}\n",
      security.empty() ? "false" : "true", count, create.pct(0.5), create.pct(1.0), match.pct(0.5),
      match.pct(1.0));
  return 0;
}
