// Station file validation: every check names the field and where it was written.
#include "config/station.hpp"

#include <arpa/inet.h>
#include <tinyxml2.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <memory>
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

/// Where a check's refusal points: at the field in the file, or, for the view of one antenna
/// (antenna_view), at the antenna's entry where that entry wrote the field and at the station's own
/// field, naming the antenna, where the antenna takes the station's.
class Where {
 public:
  explicit Where(const TextProtoFile& file) : file_(file) {}
  Where(const TextProtoFile& file, int antenna, std::string name)
      : file_(file), antenna_(antenna), name_(std::move(name)) {}
  ConfigError error(const std::string& field_path, const std::string& reason) const {
    if (antenna_ < 0) return file_.error(field_path, reason);
    const std::string own = "antenna[" + std::to_string(antenna_) + "]." + field_path;
    if (file_.written_depth(own) >= 2 || file_.written_depth(field_path) == 0)
      return file_.error(own, reason);
    return file_.error(field_path, reason + " (antenna '" + name_ + "', which takes it from the station)");
  }

 private:
  const TextProtoFile& file_;
  int antenna_ = -1;
  std::string name_;
};

/// Every numeric field of m (set or defaulted, recursively): finite and within its declared range.
void check_ranges(const Where& file, const pb::Message& m, const std::string& prefix) {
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

void check_placement(const TextProtoFile& file, const Station& s, const std::vector<Station>& views,
                     const std::vector<Where>& where);

/// A station's or an antenna's name: it keys topics and names a DDS partition.
void check_name(const TextProtoFile& file, const std::string& field, const std::string& name,
                const char* whose) {
  if (name.empty())
    throw file.error(field,
                     std::string("missing: ") + whose + " needs a name (the antenna key on every topic)");
  for (const char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.')
      throw file.error(field, "'" + name +
                                  "': an antenna's name is letters, digits, '-', '_' and '.' (it keys every "
                                  "topic and names the antenna's DDS partition)");
}

/// The checks of one antenna's sections (the station's own, or one antenna's view of them).
void check_sections(const Where& file, const Station& s) {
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

void validate(const TextProtoFile& file, const Station& s) {
  check_name(file, "name", s.name(), "the station");
  if (s.antenna_size() == 0) {
    check_sections(Where(file), s);
  } else {
    // Every number where it was written (the antennas' entries too), then each antenna's view whole.
    check_ranges(Where(file), s, "");
    for (int i = 0; i < s.antenna_size(); ++i) {
      const std::string p = "antenna[" + std::to_string(i) + "].name";
      const std::string& name = s.antenna(i).name();
      check_name(file, p, name, "an antenna");
      if (name == s.name())
        throw file.error(p, "'" + name +
                                "' is the station's name, which keys its station-wide processes (launchers, "
                                "the recorder): name the antenna otherwise");
      for (int j = 0; j < i; ++j)
        if (s.antenna(j).name() == name) throw file.error(p, "antenna '" + name + "' is declared twice");
    }
  }
  // Each antenna's view (the station itself when it has no antenna entries) and where its refusals point.
  std::vector<Station> views;
  std::vector<Where> where;
  if (s.antenna_size() == 0) {
    views.push_back(s);
    where.emplace_back(file);
  }
  for (int i = 0; i < s.antenna_size(); ++i) {
    views.push_back(antenna_view(s, s.antenna(i).name()));
    where.emplace_back(file, i, s.antenna(i).name());
    check_sections(where.back(), views.back());
  }
  check_placement(file, s, views, where);
}

/// Hosts and placements: names and addresses unique, every placement a station process on a declared
/// host (and, in a station of several antennas, of a declared antenna), no process of one antenna twice
/// on one host, and the hardware address where the sim is placed; each antenna's own hardware link, and
/// on a host it shares with another antenna, its own console port and monitor database.
void check_placement(const TextProtoFile& file, const Station& s, const std::vector<Station>& views,
                     const std::vector<Where>& where) {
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
  const bool several = s.antenna_size() > 0;
  auto antenna_index = [&](const std::string& name) {
    for (int i = 0; i < s.antenna_size(); ++i)
      if (s.antenna(i).name() == name) return i;
    return several ? -1 : 0;
  };
  const std::string antenna_list = quoted_antenna_names(s);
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
    if (!several && !pl.antenna().empty())
      throw file.error(p + "antenna", "'" + pl.antenna() +
                                          "': this station declares no antennas (antenna { name " +
                                          "... }); it is the one antenna '" + s.name() + "'");
    if (several && !serves_one_antenna(pl.process()) && !pl.antenna().empty())
      throw file.error(p + "antenna",
                       pl.process() + " serves the whole station, not one antenna: leave it out");
    if (several && serves_one_antenna(pl.process()) && pl.antenna().empty())
      throw file.error(p + "antenna", "missing: this station has the antennas " + antenna_list +
                                          "; name the one this " + pl.process() + " serves");
    if (several && serves_one_antenna(pl.process()) && antenna_index(pl.antenna()) < 0)
      throw file.error(p + "antenna",
                       "'" + pl.antenna() + "' is not an antenna of this station (" + antenna_list + ")");
    for (int j = 0; j < i; ++j)
      if (s.placement(j).process() == pl.process() && s.placement(j).host() == pl.host() &&
          s.placement(j).antenna() == pl.antenna())
        throw file.error(p + "process",
                         pl.process() + (pl.antenna().empty() ? "" : " of antenna '" + pl.antenna() + "'") +
                             " is placed on host '" + pl.host() + "' twice");
    if (pl.process() == "meridian-sim") {
      const int k = antenna_index(pl.antenna());
      const auto& hw = views[k].hardware();
      if (hw.host() != find_host(s, pl.host())->address())
        throw where[k].error("hardware.host", "'" + hw.host() + "': the sim is placed on host '" + pl.host() +
                                                  "' (" + find_host(s, pl.host())->address() +
                                                  "), where the gateway must reach it");
    }
  }
  // Two antennas' hardware links are two links: never one address and port.
  for (std::size_t i = 0; i < views.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (views[i].hardware().host() == views[j].hardware().host() &&
          views[i].hardware().port() == views[j].hardware().port())
        throw where[i].error("hardware.port", views[i].hardware().host() + ":" +
                                                  std::to_string(views[i].hardware().port()) +
                                                  " is antenna '" + views[j].name() +
                                                  "''s hardware link too: each antenna's sim or hardware "
                                                  "listens on its own port");
  // A console never on the port where a sim of the same host listens for its gateway.
  for (const auto& web : s.placement()) {
    if (web.process() != "meridian-web") continue;
    const int kw = antenna_index(web.antenna());
    for (const auto& sim : s.placement()) {
      if (sim.process() != "meridian-sim" || sim.host() != web.host() || kw < 0) continue;
      const int ks = antenna_index(sim.antenna());
      if (ks >= 0 && views[ks].hardware().port() == views[kw].web().port())
        throw where[kw].error("web.port",
                              "port " + std::to_string(views[kw].web().port()) + " of host '" + web.host() +
                                  "' is where the sim" +
                                  (several ? " of antenna '" + sim.antenna() + "'" : std::string()) +
                                  " listens for its gateway (hardware.port)");
    }
  }
  // On a host that two antennas share: each console on its own port, each monitor with its own database.
  for (int i = 0; i < s.placement_size(); ++i)
    for (int j = 0; j < i; ++j) {
      const auto &a = s.placement(i), &b = s.placement(j);
      if (!several || a.host() != b.host() || a.process() != b.process() || a.antenna() == b.antenna())
        continue;
      const int ka = antenna_index(a.antenna()), kb = antenna_index(b.antenna());
      if (a.process() == "meridian-web" && views[ka].web().port() == views[kb].web().port())
        throw where[ka].error("web.port", "port " + std::to_string(views[ka].web().port()) +
                                              " is the console of antenna '" + b.antenna() +
                                              "' too, on host '" + a.host() + "'");
      if (a.process() == "meridian-monitor" &&
          views[ka].monitor().database() == views[kb].monitor().database())
        throw where[ka].error("monitor.database", "'" + views[ka].monitor().database() +
                                                      "' is the database of antenna '" + b.antenna() +
                                                      "''s monitor too, on host '" + a.host() +
                                                      "': each antenna's alarms and reports are its own");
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
    for (const auto& v : views)
      if (h->address() == v.hardware().host() && ds.port() == v.hardware().port())
        throw file.error(p + "port", "port " + std::to_string(ds.port()) + " of host '" + ds.host() +
                                         "' is the hardware link's (hardware.port" +
                                         (several ? " of antenna '" + v.name() + "'" : std::string()) + ")");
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
  // (The non-throwing forms: a name the system refuses, too long for one, is a file that is not there.)
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (!fs::exists(st)) throw file.error("dds.profiles", "QoS profile file not found: " + path);
  if (!fs::is_regular_file(st)) throw file.error("dds.profiles", path + " is not a file");
  if (fs::file_size(path, ec) == 0 || ec)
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

StationFile load_station(const std::string& path, const std::string& antenna) {
  StationFile out;
  out.path = path;
  TextProtoFile file(path, out.station);
  validate(file, out.station);
  out.name = out.station.name();
  if (!antenna.empty()) {
    try {
      out.station = antenna_view(out.station, antenna);
    } catch (const std::runtime_error& e) {
      throw file.error(out.station.antenna_size() ? "antenna" : "name", e.what());
    }
    out.antenna = antenna;
  }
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

namespace {
/// `from`'s fields in place of `to`'s (one message type): a field it sets replaces, a repeated one it sets
/// replaces the list whole, a message field it sets is laid over the other field by field.
void overlay(google::protobuf::Message& to, const google::protobuf::Message& from) {
  namespace pb = google::protobuf;
  std::vector<const pb::FieldDescriptor*> set;
  from.GetReflection()->ListFields(from, &set);
  std::unique_ptr<pb::Message> flat(from.New());
  flat->CopyFrom(from);
  for (const auto* f : set) {
    if (f->is_repeated()) {
      to.GetReflection()->ClearField(&to, f);
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      overlay(*to.GetReflection()->MutableMessage(&to, f), from.GetReflection()->GetMessage(from, f));
      flat->GetReflection()->ClearField(flat.get(), f);
    }
  }
  to.MergeFrom(*flat);  // the scalars, and the repeated fields cleared above
}
}  // namespace

std::vector<std::string> antenna_names(const Station& station) {
  std::vector<std::string> out;
  for (const auto& a : station.antenna()) out.push_back(a.name());
  if (out.empty()) out.push_back(station.name());
  return out;
}

std::string quoted_antenna_names(const Station& station) {
  std::string list;
  for (const auto& a : antenna_names(station)) list += (list.empty() ? "'" : ", '") + a + "'";
  return list;
}

Station antenna_view(const Station& station, const std::string& name) {
  namespace pb = google::protobuf;
  if (station.antenna_size() == 0) {
    if (name == station.name()) return station;
    throw std::runtime_error("no antenna '" + name + "': this station is the one antenna '" + station.name() +
                             "' (it declares no antenna entries)");
  }
  const Antenna* entry = nullptr;
  for (const auto& a : station.antenna())
    if (a.name() == name) entry = &a;
  if (!entry)
    throw std::runtime_error("no antenna '" + name +
                             "' in this station (its antennas: " + quoted_antenna_names(station) + ")");
  Station view = station;
  view.clear_antenna();
  view.set_name(name);
  std::vector<const pb::FieldDescriptor*> sections;
  entry->GetReflection()->ListFields(*entry, &sections);
  for (const auto* f : sections) {
    if (f->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) continue;  // the name
    const auto* into = Station::descriptor()->FindFieldByName(f->name());
    overlay(*view.GetReflection()->MutableMessage(&view, into),
            entry->GetReflection()->GetMessage(*entry, f));
  }
  view.clear_placement();
  for (const auto& pl : station.placement())
    if (pl.antenna() == name) {
      auto* own = view.add_placement();
      *own = pl;
      own->clear_antenna();
    }
  return view;
}

bool serves_one_antenna(const std::string& process) { return process != "meridian-recorder"; }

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
