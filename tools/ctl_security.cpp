// meridianctl security init | rotate | revoke | status.
#include "ctl_security.hpp"

#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>

#include "config/station.hpp"
#include "dds/participant.hpp"
#include "security/security.hpp"

namespace meridian::tools {

namespace ms = meridian::security;

namespace {

std::string dir_of(const SecurityAsk& ask, const meridian::config::StationFile& file) {
  if (!ask.out.empty()) return ask.out;
  if (!file.security_dir.empty()) return file.security_dir;
  throw std::runtime_error(file.path + " has no security { dir } and no --out was given");
}

ms::Domains parse_domains(const std::string& text, std::uint32_t station_domain) {
  if (text.empty()) return {station_domain, station_domain};
  if (text == "any") return {0, meridian::dds::kMaxDomain};
  const auto number = [&](const std::string& s) {
    std::size_t used = 0;
    unsigned long v = 0;
    try {
      v = std::stoul(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || s.empty() || v > meridian::dds::kMaxDomain)
      throw std::runtime_error("--domains " + text + ": give N, MIN-MAX within 0.." +
                               std::to_string(meridian::dds::kMaxDomain) + ", or any");
    return static_cast<std::uint32_t>(v);
  };
  const auto dash = text.find('-');
  if (dash == std::string::npos) return {number(text), number(text)};
  ms::Domains d{number(text.substr(0, dash)), number(text.substr(dash + 1))};
  if (d.min > d.max) throw std::runtime_error("--domains " + text + ": MIN is above MAX");
  return d;
}

/// The antennas with identities of their own: the station file's antenna entries (none for a station of
/// one antenna) and any the directory's manifest lists besides.
std::vector<std::string> antennas_of(const meridian::config::StationFile& file, const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& a : file.station.antenna()) out.push_back(a.name());
  if (!dir.empty())
    for (const auto& a : ms::read_manifest(dir).antennas)
      if (std::find(out.begin(), out.end(), a) == out.end()) out.push_back(a);
  return out;
}

std::string utc(std::time_t t) {
  char buf[32];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

int security_init(const SecurityAsk& ask) {
  try {
    const auto file = meridian::config::load_station(ask.station_path);
    ms::InitOptions o;
    o.station = file.station.name();
    o.domains = parse_domains(ask.domains, file.station.dds().domain());
    o.days = ask.days;
    o.antennas = antennas_of(file, "");
    const std::string dir = dir_of(ask, file);
    ms::init(dir, o);
    const ms::Layout l(dir);
    std::string range = std::to_string(o.domains.min);
    if (o.domains.max != o.domains.min) range.append("-").append(std::to_string(o.domains.max));
    std::cout << "security for station " << o.station << " in " << l.dir.string() << " (domains " << range
              << ", identities valid " << o.days << " days)\n";
    for (const auto& id : ms::identities(o.antennas))
      std::cout << "  " << l.identity_dir(id).string() << "\n";
    std::cout << "The CA keys are in " << (l.dir / "private").string()
              << ": keep them off the station's machines between renewals (docs/security.md).\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "meridianctl security init: " << e.what() << "\n";
    return 1;
  }
}

int security_rotate(const SecurityAsk& ask) {
  try {
    const auto file = meridian::config::load_station(ask.station_path);
    const std::string dir = dir_of(ask, file);
    // All: every antenna's too, one the station file gained since init included.
    const auto which = ask.identities.empty() ? ms::identities(antennas_of(file, dir)) : ask.identities;
    for (const auto& id : ms::rotate(dir, ask.days, which)) {
      ms::check_identity(dir, id);
      std::cout << id << ": renewed, valid until " << utc(ms::certificate_not_after(ms::Layout(dir).cert(id)))
                << "\n";
    }
    std::cout
        << "Running processes keep their sessions; each presents its new identity when it next starts.\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "meridianctl security rotate: " << e.what() << "\n";
    return 1;
  }
}

int security_revoke(const SecurityAsk& ask) {
  try {
    const auto file = meridian::config::load_station(ask.station_path);
    const std::string dir = dir_of(ask, file);
    const auto done = ms::revoke(dir, ask.identities);
    for (const auto& r : done)
      std::cout << "revoked certificate serial " << r.serial << " at " << utc(r.at) << "\n";
    for (const auto& id : ask.identities) {
      try {
        ms::check_identity(dir, id);
        std::cout << id << ": not refused (?)\n";
      } catch (const ms::SecurityError& e) {
        std::cout << e.what() << "\n";
      }
    }
    std::cout << "The list is " << ms::Layout(dir).crl().string()
              << ": copy it with the directory to every host; each process checks its peers against it from "
                 "its next start. Issue the identity anew with meridianctl security rotate --only NAME.\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "meridianctl security revoke: " << e.what() << "\n";
    return 1;
  }
}

int security_status(const SecurityAsk& ask) {
  try {
    const auto file = meridian::config::load_station(ask.station_path);
    const std::string dir = dir_of(ask, file);
    const auto o = ms::read_manifest(dir);
    const ms::Layout l(dir);
    nlohmann::json out = nlohmann::json::array();
    int bad = 0;
    for (const auto& id : ms::identities(antennas_of(file, dir))) {
      nlohmann::json row{{"identity", id}};
      try {
        ms::check_identity(dir, id);
        row["ok"] = true;
        const auto until = ms::certificate_not_after(l.cert(id));
        row["valid_until"] = utc(until);
        row["days_left"] = static_cast<double>(until - std::time(nullptr)) / 86400.0;
      } catch (const std::exception& e) {
        row["ok"] = false;
        row["error"] = e.what();
        ++bad;
      }
      const auto g = ms::grant_of(id);
      row["publish"] = g.publish;
      row["subscribe"] = g.subscribe;
      row["publish_partitions"] = g.publish_partitions;
      row["subscribe_partitions"] = g.subscribe_partitions;
      out.push_back(row);
    }
    nlohmann::json revoked = nlohmann::json::array();
    std::string crl_error;
    try {
      for (const auto& r : ms::revocations(dir)) revoked.push_back({{"serial", r.serial}, {"at", utc(r.at)}});
    } catch (const std::exception& e) {
      crl_error = e.what();
      ++bad;
    }
    if (ask.json) {
      nlohmann::json j{
          {"station", o.station}, {"dir", l.dir.string()}, {"identities", out}, {"revoked", revoked}};
      if (!crl_error.empty()) j["revocation_error"] = crl_error;
      std::cout << j.dump(1) << "\n";
    } else {
      std::cout << "station " << o.station << ", " << l.dir.string() << "\n";
      if (!crl_error.empty())
        std::cout << "  REFUSED: " << crl_error << "\n";
      else if (!revoked.empty())
        std::cout << "  revocation list " << l.crl().string() << ": " << revoked.size()
                  << " certificate(s)\n";
      for (const auto& r : out) {
        std::cout << "  " << r["identity"].get<std::string>() << ": ";
        if (r["ok"].get<bool>())
          std::cout << "valid until " << r["valid_until"].get<std::string>() << ", publishes "
                    << r["publish"].size() << " topics, subscribes " << r["subscribe"].size() << "\n";
        else
          std::cout << "REFUSED: " << r["error"].get<std::string>() << "\n";
      }
    }
    return bad ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "meridianctl security status: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace meridian::tools
