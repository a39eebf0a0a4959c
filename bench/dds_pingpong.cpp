// DDS ping-pong between two processes on this machine, with the control QoS class: the transport floor
// beside which the station's frame-to-drive latency is read.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <thread>

#include "clockPubSubTypes.h"
#include "config/station.hpp"
#include "dds/service.hpp"
#include "time/loop_stats.hpp"

namespace msg = meridian::msg;
using meridian::dds::QosClass;
using namespace std::chrono_literals;

int main(int argc, char** argv) {
  CLI::App app{"dds_pingpong"};
  std::string role = "ping", profiles;
  int domain = 230, count = 2000;
  app.add_option("role", role)->check(CLI::IsMember({"ping", "pong"}));
  app.add_option("--profiles", profiles)->required();
  app.add_option("--domain", domain);
  app.add_option("--count", count);
  CLI11_PARSE(app, argc, argv);
  meridian::dds::install_stop_handlers();
  meridian::dds::Participant p(profiles, static_cast<std::uint32_t>(domain), "pingpong-" + role);
  const bool ping = role == "ping";
  auto out = p.writer<msg::ClockTickPubSubType>(ping ? "bench/ping" : "bench/pong", QosClass::kControl);
  auto in = p.reader<msg::ClockTickPubSubType>(ping ? "bench/pong" : "bench/ping", QosClass::kControl);
  msg::ClockTick t;
  t.antenna("bench");
  if (!ping) {
    while (!meridian::dds::stop_requested()) {
      if (!in.wait(100ms)) continue;
      while (in.take(t)) out.write(t);
    }
    return 0;
  }
  while (out.matched() == 0 && !meridian::dds::stop_requested()) std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(500ms);
  meridian::time::DurationSamples rtt(static_cast<std::size_t>(count));
  int lost = 0;
  for (int i = 0; i < count + 100 && !meridian::dds::stop_requested(); ++i) {
    t.seq(static_cast<std::uint64_t>(i));
    const auto t0 = std::chrono::steady_clock::now();
    out.write(t);
    msg::ClockTick back;
    bool got = false;
    while (!got && std::chrono::steady_clock::now() - t0 < 1s) {
      if (!in.wait(10ms)) continue;
      while (in.take(back)) got = got || back.seq() == static_cast<std::uint64_t>(i);
    }
    if (!got) ++lost;
    if (got && i >= 100)
      rtt.add(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                  .count());  // first 100: warm-up
    std::this_thread::sleep_for(1ms);
  }
  std::printf("{\"round_trip\":%s,\"lost\":%d}\n", rtt.json().c_str(), lost);
  return 0;
}
