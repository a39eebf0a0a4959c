// A deployed station's machines as the station file places them: which host this machine is, and the
// part of each participant's DDS set-up that varies per host (discovery role and servers, the interfaces
// DDS may use), generated from the station file into a participant profile. The QoS stays in the
// profiles file; nothing generated here is hand-edited (`meridianctl deploy profile` shows it).
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "config.pb.h"

namespace meridian::config {

/// The host entry this machine is: `wanted` when given (an error when the file has no such host), else the
/// one whose address is one of `local_addresses` or whose name is `hostname`. Throws std::runtime_error
/// naming what was looked for.
const Host& pick_host(const Station& station, const std::string& wanted,
                      const std::vector<std::string>& local_addresses, const std::string& hostname);

/// This machine's IPv4 addresses (every interface that is up) and its host name.
std::vector<std::string> local_ipv4_addresses();
std::string local_hostname();

/// True when participants of this station need a per-host profile: discovery servers, or an interface
/// allow-list on some host.
bool needs_host_profile(const Station& station);

/// The index in dds.discovery.server of the server `host` runs, if any.
std::optional<int> discovery_server_on(const Station& station, const std::string& host);

/// The GUID prefix of discovery server `index` on `domain` (12 bytes, "4d.45.52..." dotted hex): fixed by
/// the station file, so that clients name the server before it runs and a restarted server is the same one.
std::string discovery_server_prefix(unsigned domain, int index);

/// A participant profile for processes on `host` (as a server when `server_index` is set), named
/// `name()`, in Fast DDS XML: the discovery protocol and the servers to contact, the server's listening
/// locator, and a UDPv4 transport limited to the host's interfaces. Only those fields are taken from it;
/// the rest of the participant's QoS is the profiles file's `meridian_participant`.
struct HostProfile {
  std::string name;  // "meridian_participant@ops" or "meridian_discovery@ops"
  std::string xml;
};
HostProfile host_participant_profile(const Station& station, const std::string& host, unsigned domain,
                                     std::optional<int> server_index = std::nullopt);

}  // namespace meridian::config
