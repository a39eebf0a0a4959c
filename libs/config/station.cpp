// Station file validation: every check names the field and where it was written.
#include "config/station.hpp"

#include <arpa/inet.h>
#include <tinyxml2.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "config/text_proto.hpp"
#include "control/compensator.hpp"

namespace meridian::config {

namespace {
namespace pb = google::protobuf;

std::string number(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

/// The range written next to a field in idl/config.proto, as words ("> 0 and <= 100"); "" when none.
std::string range_text(const pb::FieldDescriptor* fd) {
  const auto& o = fd->options();
  std::string lo, hi;
  if (o.HasExtension(ge)) lo = ">= " + number(o.GetExtension(ge));
  if (o.HasExtension(gt)) lo = "> " + number(o.GetExtension(gt));
  if (o.HasExtension(le)) hi = "<= " + number(o.GetExtension(le));
  if (o.HasExtension(lt)) hi = "< " + number(o.GetExtension(lt));
  if (lo.empty()) return hi;
  return hi.empty() ? lo : lo + " and " + hi;
}

bool in_range(const pb::FieldDescriptor* fd, double v) {
  const auto& o = fd->options();
  if (o.HasExtension(ge) && !(v >= o.GetExtension(ge))) return false;
  if (o.HasExtension(gt) && !(v > o.GetExtension(gt))) return false;
  if (o.HasExtension(le) && !(v <= o.GetExtension(le))) return false;
  if (o.HasExtension(lt) && !(v < o.GetExtension(lt))) return false;
  return true;
}

double numeric(const pb::Message& m, const pb::FieldDescriptor* fd, int index) {
  const auto* r = m.GetReflection();
  using F = pb::FieldDescriptor;
  const bool rep = index >= 0;
  switch (fd->cpp_type()) {
    case F::CPPTYPE_DOUBLE:
      return rep ? r->GetRepeatedDouble(m, fd, index) : r->GetDouble(m, fd);
    case F::CPPTYPE_FLOAT:
      return rep ? r->GetRepeatedFloat(m, fd, index) : r->GetFloat(m, fd);
    case F::CPPTYPE_INT32:
      return rep ? r->GetRepeatedInt32(m, fd, index) : r->GetInt32(m, fd);
    case F::CPPTYPE_UINT32:
      return rep ? r->GetRepeatedUInt32(m, fd, index) : r->GetUInt32(m, fd);
    case F::CPPTYPE_INT64:
      return static_cast<double>(rep ? r->GetRepeatedInt64(m, fd, index) : r->GetInt64(m, fd));
    case F::CPPTYPE_UINT64:
      return static_cast<double>(rep ? r->GetRepeatedUInt64(m, fd, index) : r->GetUInt64(m, fd));
    default:
      return 0.0;
  }
}

/// Every numeric field of m (set or defaulted, recursively): finite and within its declared range.
void check_ranges(const TextProtoFile& file, const pb::Message& m, const std::string& prefix) {
  const auto* d = m.GetDescriptor();
  const auto* r = m.GetReflection();
  for (int f = 0; f < d->field_count(); ++f) {
    const auto* fd = d->field(f);
    const std::string path = prefix + fd->name();
    if (fd->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (fd->is_repeated()) {
        for (int i = 0; i < r->FieldSize(m, fd); ++i)
          check_ranges(file, r->GetRepeatedMessage(m, fd, i), path + "[" + std::to_string(i) + "].");
      } else if (r->HasField(m, fd)) {
        check_ranges(file, r->GetMessage(m, fd), path + ".");
      }
      continue;
    }
    if (!is_numeric_field(fd)) continue;
    const int n = fd->is_repeated() ? r->FieldSize(m, fd) : 1;
    for (int i = 0; i < n; ++i) {
      const double v = numeric(m, fd, fd->is_repeated() ? i : -1);
      const std::string where = fd->is_repeated() ? path + "[" + std::to_string(i) + "]" : path;
      if (!std::isfinite(v)) throw file.error(where, "must be a finite number, is " + number(v));
      if (!in_range(fd, v)) throw file.error(where, "is " + number(v) + ", must be " + range_text(fd));
    }
  }
}

void check_placement(const TextProtoFile& file, const Station& s);

void validate(const TextProtoFile& file, const Station& s) {
  if (s.name().empty())
    throw file.error("name", "missing: the station needs a name (the antenna key on every topic)");
  for (const char c : s.name())
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.')
      throw file.error("name", "'" + s.name() +
                                   "': an antenna's name is letters, digits, '-', '_' and '.' (it keys every "
                                   "topic and names the antenna's DDS partition)");
  if (!s.has_site()) throw file.error("site", "missing");
  if (s.mount().type() == MOUNT_UNSET) throw file.error("mount.type", "missing: AZEL or XY");
  if (s.mount().axis_size() != 2)
    throw file.error("mount.axis",
                     "exactly two axes are needed, found " + std::to_string(s.mount().axis_size()));
  if (s.plant().axis_size() > 2) throw file.error("plant.axis", "at most two entries (one per axis)");
  if (s.pointing().encoder_correction_deg_size() != 0 && s.pointing().encoder_correction_deg_size() != 2)
    throw file.error("pointing.encoder_correction_deg", "none or one value per axis (two)");
  // Every number against the range idl/config.proto declares for it; then what relates fields.
  check_ranges(file, s, "");
  for (int i = 0; i < 2; ++i) {
    const auto& a = s.mount().axis(i);
    const std::string p = "mount.axis[" + std::to_string(i) + "].";
    if (!(a.min_deg() < a.max_deg()))
      throw file.error(p + "max_deg", "software limits need min_deg < max_deg");
    if (!(a.stow_deg() >= a.min_deg() && a.stow_deg() <= a.max_deg()))
      throw file.error(p + "stow_deg", "must lie within the software limits");
    if (!(a.end_stop_margin_deg() > a.limit_switch_margin_deg()))
      throw file.error(p + "end_stop_margin_deg", "end stops must lie beyond the limit switches");
  }
  const auto& sv = s.servo();
  const double period = 1.0 / sv.rate_hz();
  struct Corner {
    const char* field;
    double tau;
  };
  for (const Corner c : {Corner{"servo.a_lag_s", sv.a_lag_s()}, Corner{"servo.b_lead_s", sv.b_lead_s()},
                         Corner{"servo.b_lag_s", sv.b_lag_s()}, Corner{"servo.c_lead_s", sv.c_lead_s()}}) {
    if (period / (2.0 * c.tau) >= M_PI / 2.0)
      throw file.error(c.field, "corner frequency is above the Nyquist frequency of servo.rate_hz");
  }
  if (!(sv.stale_brake_s() > sv.stale_hold_s()))
    throw file.error("servo.stale_brake_s", "needs stale_hold_s < stale_brake_s");
  if (sv.stale_hold_s() < period)
    throw file.error("servo.stale_hold_s", "must be at least one servo period (1 / servo.rate_hz)");
  if (sv.stall_time_s() < 2.0 * period)
    throw file.error("servo.stall_time_s", "must be at least two servo periods");
  for (int i = 0; i < s.plant().axis_size(); ++i) {
    const auto& pa = s.plant().axis(i);
    if (pa.static_friction_nm() < pa.coulomb_friction_nm())
      throw file.error("plant.axis[" + std::to_string(i) + "].static_friction_nm",
                       "breakaway friction must be >= Coulomb friction");
  }
  if (s.hardware().reconnect_max_s() < s.hardware().reconnect_min_s())
    throw file.error("hardware.reconnect_max_s", "must be >= hardware.reconnect_min_s");
  check_placement(file, s);
  const auto& mo = s.monitor();
  if (!(mo.oil_warning_c() < mo.oil_critical_c()))
    throw file.error("monitor.oil_critical_c", "must be above monitor.oil_warning_c");
  if (mo.database().empty()) throw file.error("monitor.database", "must name a file");
  for (int i = 0; i < mo.limit_size(); ++i) {
    const auto& l = mo.limit(i);
    const std::string p = "monitor.limit[" + std::to_string(i) + "].";
    if (l.code().empty()) throw file.error(p + "code", "missing: the alarm this limit raises");
    if (l.channel().empty()) throw file.error(p + "channel", "missing: the health channel it watches");
    if (!l.has_min() && !l.has_max() && !l.has_ripple_max())
      throw file.error(p + "min", "a limit needs min, max or ripple_max");
    if (l.has_min() && l.has_max() && !(l.min() < l.max())) throw file.error(p + "max", "must be above min");
  }
}

/// Hosts and placements: names and addresses unique, every placement a station process on a declared
/// host, no process twice on one host, and the hardware address where the sim is placed.
void check_placement(const TextProtoFile& file, const Station& s) {
  for (int i = 0; i < s.host_size(); ++i) {
    const auto& h = s.host(i);
    const std::string p = "host[" + std::to_string(i) + "].";
    if (h.name().empty()) throw file.error(p + "name", "missing: the host's name");
    for (const char c : h.name())
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_')
        throw file.error(p + "name", "'" + h.name() + "': a host's name is letters, digits, '-' and '_'");
    in_addr a{};
    if (inet_pton(AF_INET, h.address().c_str(), &a) != 1)
      throw file.error(p + "address", "'" + h.address() + "' is not an IPv4 address");
    for (int j = 0; j < i; ++j) {
      if (s.host(j).name() == h.name())
        throw file.error(p + "name", "host '" + h.name() + "' is declared twice");
      if (s.host(j).address() == h.address())
        throw file.error(p + "address",
                         "hosts '" + s.host(j).name() + "' and '" + h.name() + "' share " + h.address());
    }
  }
  for (int i = 0; i < s.placement_size(); ++i) {
    const auto& pl = s.placement(i);
    const std::string p = "placement[" + std::to_string(i) + "].";
    bool known = false;
    for (const char* name : kStationProcesses) known = known || pl.process() == name;
    if (!known) {
      std::string list;
      for (const char* name : kStationProcesses) list += std::string(list.empty() ? "" : ", ") + name;
      throw file.error(p + "process", "'" + pl.process() + "' is not a station process (" + list + ")");
    }
    if (!find_host(s, pl.host()))
      throw file.error(p + "host", "'" + pl.host() + "' is not a declared host (host { name address })");
    for (int j = 0; j < i; ++j)
      if (s.placement(j).process() == pl.process() && s.placement(j).host() == pl.host())
        throw file.error(p + "process", pl.process() + " is placed on host '" + pl.host() + "' twice");
    if (pl.process() == "meridian-sim" && s.hardware().host() != find_host(s, pl.host())->address())
      throw file.error("hardware.host", "'" + s.hardware().host() + "': the sim is placed on host '" +
                                            pl.host() + "' (" + find_host(s, pl.host())->address() +
                                            "), where the gateway must reach it");
  }
  if (s.supervision().restart_max_s() < s.supervision().restart_min_s())
    throw file.error("supervision.restart_max_s", "must be >= supervision.restart_min_s");
  for (int i = 0; i < s.host_size(); ++i) {
    const auto& h = s.host(i);
    bool own = h.interface_size() == 0;
    for (int k = 0; k < h.interface_size(); ++k) {
      in_addr a{};
      if (inet_pton(AF_INET, h.interface(k).c_str(), &a) != 1)
        throw file.error("host[" + std::to_string(i) + "].interface[" + std::to_string(k) + "]",
                         "'" + h.interface(k) + "' is not an IPv4 address");
      own = own || h.interface(k) == h.address();
    }
    if (!own)
      throw file.error("host[" + std::to_string(i) + "].interface",
                       "the allow-list of host '" + h.name() + "' must hold its address " + h.address() +
                           " (its peers reach it there)");
  }
  const auto& servers = s.dds().discovery().server();
  for (int i = 0; i < servers.size(); ++i) {
    const auto& ds = servers[i];
    const std::string p = "dds.discovery.server[" + std::to_string(i) + "].";
    const Host* h = find_host(s, ds.host());
    if (!h)
      throw file.error(p + "host",
                       "'" + ds.host() + "' is not a declared host: no host runs this discovery server");
    for (int j = 0; j < i; ++j)
      if (servers[j].host() == ds.host() && servers[j].port() == ds.port())
        throw file.error(p + "port",
                         "two discovery servers on " + ds.host() + ":" + std::to_string(ds.port()));
    if (h->address() == s.hardware().host() && ds.port() == s.hardware().port())
      throw file.error(p + "port", "port " + std::to_string(ds.port()) + " of host '" + ds.host() +
                                       "' is the hardware link's (hardware.port)");
  }
  if (s.dds().discovery().peers()) {
    if (!servers.empty())
      throw file.error("dds.discovery.peers",
                       "peers and discovery servers are two ways to discover: choose one");
    if (s.host_size() == 0)
      throw file.error("dds.discovery.peers", "peers announce to the station file's hosts: declare them");
  }
  if (!servers.empty() && s.has_security())
    throw file.error("dds.discovery.server",
                     "DDS Security through discovery servers needs Fast DDS 2.10 or later (this build has "
                     "Debian's 2.9.1, whose servers cannot relay secure endpoint discovery): use "
                     "dds.discovery.peers instead (deploy/README.md, \"Discovery across machines\")");
  if (servers.size() == 1)
    throw file.error("dds.discovery.server",
                     "one discovery server is a single point of failure: add a backup on another host");
  if (!servers.empty() && servers[0].host() == servers[1].host())
    throw file.error("dds.discovery.server[1].host",
                     "the backup runs on the primary's host '" + servers[0].host() + "': put it on another");
}

/// The profiles file must exist and be Fast DDS XML (checked here, so that its error names the line
/// of the station file that points to it).
void check_profiles(const TextProtoFile& file, const std::string& path) {
  namespace fs = std::filesystem;
  if (!fs::exists(path)) throw file.error("dds.profiles", "QoS profile file not found: " + path);
  if (fs::file_size(path) == 0)
    throw file.error("dds.profiles", "the QoS profile file " + path + " is empty");
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS)
    throw file.error("dds.profiles", path + " is not well-formed XML (line " +
                                         std::to_string(doc.ErrorLineNum()) + ": " + doc.ErrorName() + ")");
  const auto* root = doc.RootElement();
  if (!root || (std::string(root->Name()) != "dds" && std::string(root->Name()) != "profiles"))
    throw file.error("dds.profiles",
                     path + " is not a Fast DDS profiles file (root element <dds> or <profiles>)");
  const auto* profiles = std::string(root->Name()) == "dds" ? root->FirstChildElement("profiles") : root;
  bool participant = false;
  for (const auto* e = profiles ? profiles->FirstChildElement("participant") : nullptr; e;
       e = e->NextSiblingElement("participant")) {
    const char* name = e->Attribute("profile_name");
    participant = participant || (name && std::string(name) == "meridian_participant");
  }
  if (!participant)
    throw file.error("dds.profiles", path + " has no <participant profile_name=\"meridian_participant\">");
}
}  // namespace

StationFile load_station(const std::string& path) {
  StationFile out;
  out.path = path;
  TextProtoFile file(path, out.station);
  validate(file, out.station);
  namespace fs = std::filesystem;
  fs::path prof(out.station.dds().profiles());
  if (prof.is_relative()) prof = fs::path(path).parent_path() / prof;
  out.profiles_path = prof.lexically_normal().string();
  check_profiles(file, out.profiles_path);
  if (out.station.has_security()) {
    if (out.station.security().dir().empty())
      throw file.error("security.dir",
                       "name the directory meridianctl security init made (or drop security)");
    fs::path dir(out.station.security().dir());
    if (dir.is_relative()) dir = fs::path(path).parent_path() / dir;
    out.security_dir = fs::absolute(dir).lexically_normal().string();
  }
  return out;
}

meridian::config::Station parse_station_text(const std::string& name, const std::string& text) {
  meridian::config::Station s;
  TextProtoFile file(name, text, s);
  validate(file, s);
  return s;
}

bool is_numeric_field(const google::protobuf::FieldDescriptor* fd) {
  using F = google::protobuf::FieldDescriptor;
  switch (fd->cpp_type()) {
    case F::CPPTYPE_DOUBLE:
    case F::CPPTYPE_FLOAT:
    case F::CPPTYPE_INT32:
    case F::CPPTYPE_UINT32:
    case F::CPPTYPE_INT64:
    case F::CPPTYPE_UINT64:
      return true;
    default:
      return false;
  }
}

meridian::control::AxisLimitsRad axis_limits_rad(const Station& station, int axis) {
  const auto& a = station.mount().axis(axis);
  return {a.min_deg() * kDegToRad, a.max_deg() * kDegToRad, a.max_rate_deg_s() * kDegToRad,
          a.max_accel_deg_s2() * kDegToRad};
}

const Host* find_host(const Station& station, const std::string& name) {
  for (const auto& h : station.host())
    if (h.name() == name) return &h;
  return nullptr;
}

double beamwidth_rad(const Receiver& receiver) {
  return 1.2 * 299792458.0 / receiver.frequency_hz() / receiver.dish_diameter_m();
}

PlantAxis plant_axis(const Station& station, int axis) {
  const auto& p = station.plant();
  if (p.axis_size() == 2) return p.axis(axis);
  if (p.axis_size() == 1) return p.axis(0);
  return PlantAxis{};
}

}  // namespace meridian::config

namespace meridian::config {

std::string range_violation(const google::protobuf::FieldDescriptor* field, double v) {
  if (!std::isfinite(v)) return "must be a finite number, is " + number(v);
  if (!in_range(field, v)) return "is " + number(v) + ", must be " + range_text(field);
  return "";
}

}  // namespace meridian::config
