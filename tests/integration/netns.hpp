// Network namespaces as the hosts of a multi-host test: no traffic leaves the machine.
#pragma once
#include <unistd.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "harness.hpp"

namespace {

/// Network namespaces for a multi-host test: a switch (a bridge in a namespace of its own) and one
/// namespace per host, each with a veth to the switch and an address of its own; all removed when it goes.
struct Hosts {
  std::string tag = "mt" + std::to_string(getpid() % 100000);
  std::string subnet;  // "10.213.N."
  std::vector<std::string> names;
  bool ok = false;
  std::string why;
  static bool sh(const std::string& c, std::string* out = nullptr) {
    const CmdResult r = run(c);
    if (out) *out = r.out;
    return r.rc == 0;
  }
  std::string ns(const std::string& host) const { return tag + "_" + host; }
  std::string address(std::size_t i) const { return subnet + std::to_string(i + 1); }
  /// `multicast`: a route for multicast on each host (Fast DDS's default discovery); without it only
  /// unicast reaches another host, as on a routed station network.
  explicit Hosts(std::vector<std::string> hosts, bool multicast = true) : names(std::move(hosts)) {
    subnet = "10.213." + std::to_string(getpid() % 250) + ".";
    const std::string sw = tag + "_sw";
    if (geteuid() != 0) {
      why = "not root: network namespaces cannot be made";
      return;
    }
    if (!fs::exists("/usr/sbin/ip")) {
      why = "no /usr/sbin/ip (iproute2)";
      return;
    }
    if (!sh("ip netns add " + sw, &why) || !sh("ip -n " + sw + " link add br0 type bridge", &why) ||
        !sh("ip -n " + sw + " link set br0 up", &why))
      return;
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::string n = ns(names[i]), a = "v" + std::to_string(i) + "a",
                        b = "v" + std::to_string(i) + "b";
      const std::string cmds[] = {
          "ip netns add " + n,
          "ip -n " + sw + " link add " + a + " type veth peer name " + b + " netns " + n,
          "ip -n " + sw + " link set " + a + " master br0",
          "ip -n " + sw + " link set " + a + " up",
          "ip -n " + n + " link set lo up",
          "ip -n " + n + " addr add " + address(i) + "/24 dev " + b,
          "ip -n " + n + " link set " + b + " up",
          multicast ? "ip -n " + n + " route add 224.0.0.0/4 dev " + b : std::string("true")};
      for (const auto& c : cmds)
        if (!sh(c, &why)) {
          why = c + ": " + why;
          return;
        }
    }
    ok = true;
  }
  ~Hosts() {
    for (const auto& h : names) sh("ip netns del " + ns(h) + " 2>/dev/null");
    sh("ip netns del " + tag + "_sw 2>/dev/null");
  }
  /// Latency on host i's link where the kernel has no netem qdisc: the host's switch port leaves the
  /// bridge, and meridian-delay-link (in the switch's namespace, run by `procs`, its output in `log`)
  /// relays every frame between it and a new port of the bridge, `delay_ms` ± `jitter_ms` later, both
  /// ways. False, with the reason in `failed`, when it cannot.
  bool delay_link(std::size_t i, double delay_ms, double jitter_ms, meridian::launch::Launcher& procs,
                  const fs::path& log, std::string* failed) {
    const std::string sw = tag + "_sw", port = "v" + std::to_string(i) + "a", d = "d" + std::to_string(i);
    if (!sh("ip -n " + sw + " link add " + d + "a type veth peer name " + d + "b", failed) ||
        !sh("ip -n " + sw + " link set " + d + "b master br0", failed) ||
        !sh("ip -n " + sw + " link set " + d + "a up", failed) ||
        !sh("ip -n " + sw + " link set " + d + "b up", failed))
      return false;
    meridian::launch::ProcessSpec spec;
    spec.name = "delay-link-" + std::to_string(i);
    spec.argv = {"/usr/sbin/ip",
                 "netns",
                 "exec",
                 sw,
                 kBin + "/meridian-delay-link",
                 port,
                 d + "a",
                 std::to_string(delay_ms),
                 std::to_string(jitter_ms)};
    spec.log = log;
    auto& relay = procs.start(spec);
    // Relaying (its sockets open) before the port leaves the bridge: frames are doubled for a moment,
    // never lost.
    if (!eventually(5, [&] { return read_text(log).find(" <-> ") != std::string::npos || !relay.alive(); }) ||
        !relay.alive()) {
      if (failed) *failed = "meridian-delay-link did not start: " + read_text(log);
      return false;
    }
    return sh("ip -n " + sw + " link set " + port + " nomaster", failed);
  }
  /// Host i's link as it was: its port back on the bridge, then the relay stopped and its ports removed.
  void undelay_link(std::size_t i, meridian::launch::Launcher& procs) {
    const std::string sw = tag + "_sw", d = "d" + std::to_string(i);
    sh("ip -n " + sw + " link set v" + std::to_string(i) + "a master br0");
    if (auto* relay = procs.find("delay-link-" + std::to_string(i))) relay->stop();
    sh("ip -n " + sw + " link del " + d + "a 2>/dev/null");
  }
  /// The command line that runs `cmd` on `host`.
  std::vector<std::string> on(const std::string& host, std::vector<std::string> cmd) const {
    std::vector<std::string> v = {"/usr/sbin/ip", "netns", "exec", ns(host)};
    v.insert(v.end(), cmd.begin(), cmd.end());
    return v;
  }
};

}  // namespace
