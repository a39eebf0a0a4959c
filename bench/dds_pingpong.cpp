// DDS ping-pong between two processes on this machine, with the control QoS class: the transport floor
// beside which the station's frame-to-drive latency is read.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <thread>

#include "clockPubSubTypes.h"
#include "config/station.hpp"
#include "dds/participant.hpp"
#include "node/cli.hpp"
#include "node/stop.hpp"
#include "time/loop_stats.hpp"

namespace msg = meridian::msg;
namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;

namespace {
// The benchmark's two topics are not station topics, so they are not in the catalogue: opened here with
// the Fast DDS API itself, on the control class's profiles, so that the floor is the control class's.
struct Endpoints {
  fdds::DataWriter* out = nullptr;
  fdds::DataReader* in = nullptr;
};
Endpoints open(meridian::dds::Participant& p, const char* out_name, const char* in_name) {
  fdds::TypeSupport type(new msg::ClockTickPubSubType());
  type.register_type(p.raw());
  auto* pub = p.raw()->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  auto* sub = p.raw()->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  auto* to = p.raw()->create_topic(out_name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* ti = p.raw()->create_topic(in_name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  Endpoints e;
  e.out = pub->create_datawriter_with_profile(
      to, meridian::dds::writer_profile(meridian::dds::QosClass::kControl));
  e.in = sub->create_datareader_with_profile(
      ti,
      meridian::dds::reader_profile(meridian::dds::QosClass::kControl, meridian::dds::ReaderDepth::kClass));
  if (!e.out || !e.in) throw std::runtime_error("cannot open the ping-pong topics");
  return e;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dds_pingpong"};
  std::string role = "ping", profiles;
  int domain = 230, count = 2000;
  double interval_ms = 1.0;
  app.add_option("role", role)->check(CLI::IsMember({"ping", "pong"}));
  app.add_option("--profiles", profiles)->required();
  app.add_option("--domain", domain);
  app.add_option("--count", count);
  app.add_option("--interval-ms", interval_ms,
                 "between round trips (default 1; the loop's period to compare at its cadence)")
      ->check(CLI::Range(0.0, 1000.0));
  if (const int rc = meridian::node::parse_command_line(app, argc, argv); rc >= 0) return rc;
  meridian::node::install_stop();
  meridian::dds::Participant p(profiles, static_cast<std::uint32_t>(domain), "pingpong-" + role);
  const bool ping = role == "ping";
  const Endpoints e = open(p, ping ? "bench/ping" : "bench/pong", ping ? "bench/pong" : "bench/ping");
  meridian::dds::Writer<msg::ClockTick> out(e.out, nullptr, "bench");
  meridian::dds::Reader<msg::ClockTick> in(e.in, "bench");
  msg::ClockTick t;
  t.antenna("bench");
  if (!ping) {
    while (!meridian::node::stop_requested()) {
      if (!in.wait(100ms)) continue;
      while (in.take(t)) out.write(t);
    }
    return 0;
  }
  while (out.matched() == 0 && !meridian::node::stop_requested()) std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(500ms);
  meridian::time::DurationSamples rtt(static_cast<std::size_t>(count));
  int lost = 0;
  // Warm-up: the first round trips (100 at the default cadence, fewer at a slow one) are not counted.
  const int warm = interval_ms >= 10.0 ? 20 : 100;
  for (int i = 0; i < count + warm && !meridian::node::stop_requested(); ++i) {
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
    if (got && i >= warm)
      rtt.add(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(interval_ms));
  }
  std::printf("{\"round_trip\":%s,\"lost\":%d}\n", rtt.json().c_str(), lost);
  return 0;
}
