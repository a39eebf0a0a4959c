#include "config/deployment.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "config/station.hpp"

namespace meridian::config {

const Host& pick_host(const Station& station, const std::string& wanted,
                      const std::vector<std::string>& local_addresses, const std::string& hostname) {
  if (station.host_size() == 0)
    throw std::runtime_error("the station file declares no hosts (host { name address }) and no placements");
  std::string names;
  for (const auto& h : station.host())
    names += (names.empty() ? "" : ", ") + h.name() + " (" + h.address() + ")";
  if (!wanted.empty()) {
    if (const auto* h = find_host(station, wanted)) return *h;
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

std::string local_hostname() {
  char hn[256] = {};
  gethostname(hn, sizeof hn - 1);
  return hn;
}

bool needs_host_profile(const Station& station) {
  if (station.dds().discovery().server_size() > 0 || station.dds().discovery().peers()) return true;
  for (const auto& h : station.host())
    if (h.interface_size() > 0) return true;
  return false;
}

std::optional<int> discovery_server_on(const Station& station, const std::string& host) {
  const auto& servers = station.dds().discovery().server();
  for (int i = 0; i < servers.size(); ++i)
    if (servers[i].host() == host) return i;
  return std::nullopt;
}

std::string discovery_server_prefix(unsigned domain, int index) {
  // "MERIDIAN", then the domain and the server's index: unique per server of a domain.
  char out[40];
  std::snprintf(out, sizeof out, "4d.45.52.49.44.49.41.4e.%02x.%02x.%02x.%02x", (domain >> 8) & 0xff,
                domain & 0xff, 0x00, static_cast<unsigned>(index) & 0xff);
  return out;
}

namespace {

std::string locator(const std::string& address, unsigned port) {
  return "<locator><udpv4><address>" + address + "</address><port>" + std::to_string(port) +
         "</port></udpv4></locator>";
}

}  // namespace

HostProfile host_participant_profile(const Station& station, const std::string& host, unsigned domain,
                                     std::optional<int> server_index) {
  const Host* h = find_host(station, host);
  if (!h) throw std::runtime_error("host '" + host + "' is not one of the station file's hosts");
  const auto& servers = station.dds().discovery().server();
  HostProfile out;
  out.name = std::string(server_index ? "meridian_discovery@" : "meridian_participant@") + host;
  std::string x;
  x += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  x += "<!-- Generated from station '" + station.name() + "' for host '" + host +
       "' (meridianctl deploy profile): do not edit; change the station file. -->\n";
  x += "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n  <profiles>\n";
  const std::string transport = "meridian_udp@" + host;
  x += "    <transport_descriptors>\n      <transport_descriptor>\n";
  x += "        <transport_id>" + transport + "</transport_id>\n        <type>UDPv4</type>\n";
  const bool peers = station.dds().discovery().peers();
  if (peers)  // how many participant ids of each peer host the announcements go to
    x += "        <maxInitialPeersRange>" +
         std::to_string(station.dds().discovery().participants_per_host()) + "</maxInitialPeersRange>\n";
  if (h->interface_size() > 0) {
    x += "        <interfaceWhiteList>\n";
    for (const auto& a : h->interface()) x += "          <address>" + a + "</address>\n";
    x += "        </interfaceWhiteList>\n";
  }
  x += "      </transport_descriptor>\n    </transport_descriptors>\n";
  x += "    <participant profile_name=\"" + out.name + "\">\n      <rtps>\n";
  if (server_index) x += "        <prefix>" + discovery_server_prefix(domain, *server_index) + "</prefix>\n";
  x += "        <userTransports><transport_id>" + transport + "</transport_id></userTransports>\n";
  x += "        <useBuiltinTransports>false</useBuiltinTransports>\n";
  x += "        <builtin>\n";
  if (!servers.empty()) {
    x += "          <discovery_config>\n";
    x += std::string("            <discoveryProtocol>") + (server_index ? "SERVER" : "CLIENT") +
         "</discoveryProtocol>\n";
    x += "            <discoveryServersList>\n";
    for (int i = 0; i < servers.size(); ++i) {
      if (server_index && *server_index == i) continue;  // a server lists the others
      const Host* sh = find_host(station, servers[i].host());
      x += "              <RemoteServer prefix=\"" + discovery_server_prefix(domain, i) + "\">\n";
      x += "                <metatrafficUnicastLocatorList>" + locator(sh->address(), servers[i].port()) +
           "</metatrafficUnicastLocatorList>\n";
      x += "              </RemoteServer>\n";
    }
    x += "            </discoveryServersList>\n";
    x += "          </discovery_config>\n";
  }
  if (peers) {
    // Every host's address with port 0: Fast DDS announces to the well-known metatraffic ports of the
    // domain's participant ids there.
    x += "          <initialPeersList>\n";
    for (const auto& peer : station.host())
      x += "            <locator><udpv4><address>" + peer.address() + "</address></udpv4></locator>\n";
    x += "          </initialPeersList>\n";
  }
  if (server_index)
    x += "          <metatrafficUnicastLocatorList>" + locator(h->address(), servers[*server_index].port()) +
         "</metatrafficUnicastLocatorList>\n";
  x += "        </builtin>\n      </rtps>\n    </participant>\n  </profiles>\n</dds>\n";
  out.xml = std::move(x);
  return out;
}

}  // namespace meridian::config
