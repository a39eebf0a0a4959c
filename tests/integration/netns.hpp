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
  /// The command line that runs `cmd` on `host`.
  std::vector<std::string> on(const std::string& host, std::vector<std::string> cmd) const {
    std::vector<std::string> v = {"/usr/sbin/ip", "netns", "exec", ns(host)};
    v.insert(v.end(), cmd.begin(), cmd.end());
    return v;
  }
};

}  // namespace
