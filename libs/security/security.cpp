// Security documents from the topic catalogue, and the station's PKI with OpenSSL's libcrypto.
#include "security/security.hpp"

#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dds/catalogue.hpp"

namespace meridian::security {

namespace fs = std::filesystem;
namespace md = meridian::dds;

namespace {

// ---- identities and grants -------------------------------------------------------------------------

/// Commands an operator may give (the command class, written by meridianctl, except the hardware's).
bool operator_publishes(const md::TopicInfo& t) {
  return t.qos == md::QosClass::kCommand && (t.writers & md::proc::Ctl) &&
         std::string_view(t.name).rfind("meridian/hw/", 0) != 0;
}

std::vector<std::string> all_topics() {
  std::vector<std::string> out;
  for (const auto& t : md::topics()) out.emplace_back(t.name);
  return out;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string iso(std::time_t t) {
  char buf[32];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::string domains_xml(const Domains& d, const std::string& indent) {
  if (d.min == d.max) return indent + "<domains><id>" + std::to_string(d.min) + "</id></domains>\n";
  return indent + "<domains><id_range><min>" + std::to_string(d.min) + "</min><max>" + std::to_string(d.max) +
         "</max></id_range></domains>\n";
}

// ---- OpenSSL helpers -------------------------------------------------------------------------------

struct Free {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(BIO* p) const { BIO_free(p); }
  void operator()(PKCS7* p) const { PKCS7_free(p); }
  void operator()(X509_STORE* p) const { X509_STORE_free(p); }
  void operator()(X509_STORE_CTX* p) const { X509_STORE_CTX_free(p); }
  void operator()(X509_CRL* p) const { X509_CRL_free(p); }
  void operator()(ASN1_TIME* p) const { ASN1_TIME_free(p); }
};
template <class T>
using Ptr = std::unique_ptr<T, Free>;

std::string ssl_error() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    if (!out.empty()) out += "; ";
    out += buf;
  }
  return out.empty() ? "no detail from OpenSSL" : out;
}

[[noreturn]] void fail(const std::string& what) { throw SecurityError(what + " (" + ssl_error() + ")"); }

Ptr<EVP_PKEY> new_key() {
  Ptr<EVP_PKEY> k(EVP_EC_gen("P-256"));
  if (!k) fail("cannot make an ECDSA P-256 key");
  return k;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw SecurityError(p.string() + ": cannot read (missing?)");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Writes `text` to `p` through a temporary file renamed over it (a reader sees the old or the new file).
void write_atomic(const fs::path& p, const std::string& text, bool secret = false) {
  fs::create_directories(p.parent_path());
  const fs::path tmp = p.string() + ".new";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw SecurityError(tmp.string() + ": cannot write");
    out << text;
    if (!out.flush()) throw SecurityError(tmp.string() + ": cannot write");
  }
  if (secret) ::chmod(tmp.c_str(), 0600);
  fs::rename(tmp, p);
}

std::string bio_text(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return std::string(data, static_cast<std::size_t>(n));
}

std::string pem_of(X509* c) {
  Ptr<BIO> b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509(b.get(), c)) fail("cannot write a certificate");
  return bio_text(b.get());
}
std::string pem_of(EVP_PKEY* k) {
  Ptr<BIO> b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_PrivateKey(b.get(), k, nullptr, nullptr, 0, nullptr, nullptr))
    fail("cannot write a key");
  return bio_text(b.get());
}

Ptr<X509> load_cert(const fs::path& p) {
  const std::string text = read_file(p);
  Ptr<BIO> b(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  Ptr<X509> c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) throw SecurityError(p.string() + ": not a PEM certificate");
  return c;
}
Ptr<EVP_PKEY> load_key(const fs::path& p) {
  const std::string text = read_file(p);
  Ptr<BIO> b(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  Ptr<EVP_PKEY> k(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr));
  if (!k) throw SecurityError(p.string() + ": not a PEM private key");
  return k;
}

void add_name(X509_NAME* n, const char* field, const std::string& value) {
  if (!X509_NAME_add_entry_by_txt(n, field, MBSTRING_UTF8,
                                  reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1, 0))
    fail(std::string("cannot set ") + field + "=" + value);
}

void add_ext(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (!ext || !X509_add_ext(cert, ext, -1)) fail(std::string("cannot add extension ") + value);
  X509_EXTENSION_free(ext);
}

/// A certificate for `key` named `cn`/`org`, signed by `issuer_key` (self-signed when `issuer` is null).
Ptr<X509> make_cert(EVP_PKEY* key, const std::string& cn, const std::string& org, X509* issuer,
                    EVP_PKEY* issuer_key, std::time_t not_before, std::time_t not_after, bool ca) {
  Ptr<X509> c(X509_new());
  if (!c) fail("cannot allocate a certificate");
  X509_set_version(c.get(), 2);
  unsigned char serial[16];
  RAND_bytes(serial, sizeof serial);
  serial[0] &= 0x7f;
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(c.get()));
  BN_free(bn);
  X509_time_adj_ex(X509_getm_notBefore(c.get()), 0, 0, &not_before);
  X509_time_adj_ex(X509_getm_notAfter(c.get()), 0, 0, &not_after);
  X509_set_pubkey(c.get(), key);
  X509_NAME* name = X509_get_subject_name(c.get());
  add_name(name, "O", org);
  add_name(name, "CN", cn);
  X509_set_issuer_name(c.get(), issuer ? X509_get_subject_name(issuer) : name);
  X509* iss = issuer ? issuer : c.get();
  if (ca) {
    add_ext(c.get(), iss, NID_basic_constraints, "critical,CA:TRUE");
    add_ext(c.get(), iss, NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature");
  } else {
    add_ext(c.get(), iss, NID_basic_constraints, "critical,CA:FALSE");
    add_ext(c.get(), iss, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  add_ext(c.get(), iss, NID_subject_key_identifier, "hash");
  if (!X509_sign(c.get(), issuer_key, EVP_sha256())) fail("cannot sign the certificate of " + cn);
  return c;
}

/// S/MIME clear-signed (detached, text) `text` with the permissions CA, as DDS Security expects.
std::string smime_sign(const std::string& text, X509* cert, EVP_PKEY* key) {
  Ptr<BIO> in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  const int flags = PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM;
  Ptr<PKCS7> p7(PKCS7_sign(cert, key, nullptr, in.get(), flags));
  if (!p7) fail("cannot sign a document");
  Ptr<BIO> out(BIO_new(BIO_s_mem()));
  if (!SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags)) fail("cannot write an S/MIME document");
  return bio_text(out.get());
}

/// The signed content of an S/MIME document if its signature verifies against `ca`; throws otherwise.
std::string smime_verify(const fs::path& file, X509* ca, const std::string& what) {
  const std::string text = read_file(file);
  Ptr<BIO> in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  BIO* content = nullptr;
  Ptr<PKCS7> p7(SMIME_read_PKCS7(in.get(), &content));
  Ptr<BIO> content_owner(content);
  if (!p7) throw SecurityError(what + " " + file.string() + " is not an S/MIME signed document");
  Ptr<X509_STORE> store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  Ptr<BIO> out(BIO_new(BIO_s_mem()));
  if (!PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT)) {
    ERR_clear_error();
    throw SecurityError(what + " " + file.string() +
                        ": its signature does not verify against the permissions CA (altered after signing, "
                        "or signed by another CA)");
  }
  return bio_text(out.get());
}

std::string subject_rfc2253(X509* c) {
  Ptr<BIO> b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(c), 0, XN_FLAG_RFC2253);
  return bio_text(b.get());
}

std::time_t asn1_time(const ASN1_TIME* t) {
  std::tm tm{};
  ASN1_TIME_to_tm(t, &tm);
  return timegm(&tm);
}

std::string between(const std::string& text, const std::string& open, const std::string& close) {
  const auto a = text.find(open);
  if (a == std::string::npos) return "";
  const auto b = text.find(close, a + open.size());
  if (b == std::string::npos) return "";
  return text.substr(a + open.size(), b - a - open.size());
}

std::time_t parse_iso(const std::string& s) {
  std::tm tm{};
  if (!strptime(s.c_str(), "%Y-%m-%dT%H:%M:%S", &tm)) return 0;
  return timegm(&tm);
}

std::string serial_hex(const ASN1_INTEGER* serial) {
  BIGNUM* bn = ASN1_INTEGER_to_BN(serial, nullptr);
  char* hex = bn ? BN_bn2hex(bn) : nullptr;
  std::string out = hex ? hex : "?";
  OPENSSL_free(hex);
  BN_free(bn);
  return out;
}

/// The revocation list at `path`, checked: signed by `ca` and (with `check_expiry`) not expired.
Ptr<X509_CRL> load_crl(const fs::path& path, X509* ca, bool check_expiry = true) {
  const std::string text = read_file(path);
  Ptr<BIO> b(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  Ptr<X509_CRL> crl(PEM_read_bio_X509_CRL(b.get(), nullptr, nullptr, nullptr));
  if (!crl) throw SecurityError("revocation list " + path.string() + ": not a PEM X.509 CRL");
  if (X509_CRL_verify(crl.get(), X509_get0_pubkey(ca)) != 1) {
    ERR_clear_error();
    throw SecurityError("revocation list " + path.string() +
                        ": its signature does not verify against this station's identity CA (altered, or "
                        "another CA's)");
  }
  const ASN1_TIME* next = X509_CRL_get0_nextUpdate(crl.get());
  if (check_expiry && next && X509_cmp_current_time(next) < 0)
    throw SecurityError("revocation list " + path.string() + ": it expired on " + iso(asn1_time(next)) +
                        " UTC, and the plugins would refuse every identity (revoke again to renew it)");
  return crl;
}

}  // namespace

// ---- catalogue ----------------------------------------------------------------------------------------

namespace {
/// The antenna of an identity of one ("meridian-servo.east": "east"; no binary has a '.'), "" for others.
std::string antenna_of_identity(const std::string& identity) {
  const auto dot = identity.find('.');
  return dot == std::string::npos ? std::string() : identity.substr(dot + 1);
}
}  // namespace

bool serves_one_antenna(const std::string& binary) {
  const md::ProcessInfo* p = md::find_process(binary);
  if (!p) return false;
  switch (p->id) {
    case md::Process::kCtl:
    case md::Process::kLauncher:
    case md::Process::kDiscovery:
    case md::Process::kRecorder:
    case md::Process::kScenario:
      return false;
    default:
      return true;
  }
}

std::vector<std::string> identities(const std::vector<std::string>& antennas) {
  std::vector<std::string> out;
  for (const auto& p : md::processes()) {
    if (p.id == md::Process::kCtl) continue;
    // A station of several antennas has no station-wide identity for a process that serves one: that
    // grant would reach every antenna's partition.
    if (antennas.empty() || !serves_one_antenna(p.binary)) out.emplace_back(p.binary);
  }
  for (const auto& a : antennas)
    for (const auto& p : md::processes())
      if (serves_one_antenna(p.binary)) out.emplace_back(std::string(p.binary) + "." + a);
  out.emplace_back(kOperator);
  out.emplace_back(kObserver);
  return out;
}

std::string identity_of_name(const std::string& name, const std::string& antenna) {
  std::string id = name.substr(0, name.find('@'));
  if (!antenna.empty() && serves_one_antenna(id)) id += "." + antenna;
  return id;
}

Grant grant_of(const std::string& identity) {
  // "meridian-servo.east": the process's grant within the antenna's partition.
  if (const auto dot = identity.find('.'); dot != std::string::npos) {
    const std::string binary = identity.substr(0, dot), antenna = antenna_of_identity(identity);
    if (!serves_one_antenna(binary))
      throw SecurityError("'" + identity + "': " + binary +
                          " has no identity per antenna (it is station-wide, or not a process)");
    // As the station file names an antenna (letters, digits, '-', '_', '.'): a partition, and a folder.
    const bool named = !antenna.empty() && std::all_of(antenna.begin(), antenna.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
    });
    if (!named)
      throw SecurityError("'" + identity + "': '" + antenna +
                          "' is not an antenna's name (letters, digits, '-', '_' and '.')");
    Grant g = grant_of(binary);
    // The antenna's processes publish in its partition and the default one, and subscribe in its own
    // (dds/participant.cpp); "" is the default partition.
    g.publish_partitions = {antenna, ""};
    g.subscribe_partitions = {antenna};
    return g;
  }
  Grant g;
  if (identity == kOperator) {
    for (const auto& t : md::topics())
      if (operator_publishes(t)) g.publish.emplace_back(t.name);
    g.subscribe = all_topics();
    return g;
  }
  if (identity == kObserver) {
    for (const auto& t : md::topics())
      if (t.qos == md::QosClass::kTelemetry || t.qos == md::QosClass::kState)
        g.subscribe.emplace_back(t.name);
    return g;
  }
  const md::ProcessInfo* p = md::find_process(identity);
  if (!p || p->id == md::Process::kCtl)
    throw SecurityError("'" + identity +
                        "' is not an identity of a station (operator, observer or a process)");
  const md::ProcessSet bit = md::ProcessSet{1} << static_cast<unsigned>(p->id);
  for (const auto& t : md::topics()) {
    // The console's commands are the people's at its page: they go out as the operator, and its own
    // identity publishes none of them.
    const bool console_command = p->id == md::Process::kWeb && t.qos == md::QosClass::kCommand;
    if ((t.writers & bit) && !console_command) g.publish.emplace_back(t.name);
    // The scenario runner and the recorder are tools: they record whatever they like of the station.
    if ((t.readers & bit) || p->id == md::Process::kScenario || p->id == md::Process::kRecorder ||
        p->id == md::Process::kWeb)
      g.subscribe.emplace_back(t.name);
  }
  return g;
}

std::string subject_of(const std::string& identity, const std::string& station) {
  return "CN=" + identity + ",O=Meridian " + station;
}

std::string governance_xml(const Domains& domains) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- Generated by meridianctl security init from the topic catalogue; never edited by hand. -->\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"omg_shared_ca_governance.xsd\">\n"
    << "  <domain_access_rules>\n    <domain_rule>\n"
    << domains_xml(domains, "      ")
    << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
    << "      <enable_join_access_control>true</enable_join_access_control>\n"
    << "      <discovery_protection_kind>SIGN</discovery_protection_kind>\n"
    << "      <liveliness_protection_kind>SIGN</liveliness_protection_kind>\n"
    << "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
    << "      <topic_access_rules>\n";
  for (const auto& t : md::topics()) {
    // Every topic's submessages are signed and its payload encrypted, telemetry and state included
    // (docs/security.md says why: Fast DDS 2.9.1 failed each lighter choice for telemetry on this station).
    const char* data = "ENCRYPT";
    const char* meta = "SIGN";
    x << "        <topic_rule>\n"
      << "          <topic_expression>" << t.name << "</topic_expression>\n"
      << "          <enable_discovery_protection>true</enable_discovery_protection>\n"
      << "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
      << "          <enable_read_access_control>true</enable_read_access_control>\n"
      << "          <enable_write_access_control>true</enable_write_access_control>\n"
      << "          <metadata_protection_kind>" << meta << "</metadata_protection_kind>\n"
      << "          <data_protection_kind>" << data << "</data_protection_kind>\n"
      << "        </topic_rule>\n";
  }
  x << "      </topic_access_rules>\n    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return x.str();
}

std::string permissions_xml(const std::string& identity, const std::string& subject, const Domains& domains,
                            std::time_t not_before, std::time_t not_after) {
  const Grant g = grant_of(identity);
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- Generated by meridianctl security from the topic catalogue; never edited by hand. -->\n"
    << "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"omg_shared_ca_permissions.xsd\">\n"
    << "  <permissions>\n"
    << "    <grant name=\"" << xml_escape(identity) << "\">\n"
    << "      <subject_name>" << xml_escape(subject) << "</subject_name>\n"
    << "      <validity><not_before>" << iso(not_before) << "</not_before><not_after>" << iso(not_after)
    << "</not_after></validity>\n"
    << "      <allow_rule>\n"
    << domains_xml(domains, "        ");
  const auto list = [&](const char* what, const std::vector<std::string>& topics,
                        const std::vector<std::string>& partitions) {
    if (topics.empty()) return;
    x << "        <" << what << ">\n          <topics>\n";
    for (const auto& t : topics) x << "            <topic>" << t << "</topic>\n";
    // Without this element only the default partition would be granted; "*" is every partition, an
    // empty element the default one.
    x << "          </topics>\n          <partitions>\n";
    for (const auto& p : partitions) x << "            <partition>" << xml_escape(p) << "</partition>\n";
    x << "          </partitions>\n        </" << what << ">\n";
  };
  list("publish", g.publish, g.publish_partitions);
  list("subscribe", g.subscribe, g.subscribe_partitions);
  x << "      </allow_rule>\n"
    << "      <default>DENY</default>\n"
    << "    </grant>\n  </permissions>\n</dds>\n";
  return x.str();
}

// ---- directory ------------------------------------------------------------------------------------------

Layout::Layout(const fs::path& d) : dir(fs::absolute(d).lexically_normal()) {}

InitOptions read_manifest(const fs::path& dir) {
  const Layout l(dir);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(l.manifest()));
    InitOptions o;
    o.station = j.at("station").get<std::string>();
    o.domains.min = j.at("domains").at(0).get<std::uint32_t>();
    o.domains.max = j.at("domains").at(1).get<std::uint32_t>();
    o.days = j.at("days").get<int>();
    if (j.contains("antennas")) o.antennas = j.at("antennas").get<std::vector<std::string>>();
    return o;
  } catch (const SecurityError&) {
    throw SecurityError(l.manifest().string() + ": missing: " + l.dir.string() +
                        " is not a security directory (meridianctl security init makes one)");
  } catch (const std::exception& e) {
    throw SecurityError(l.manifest().string() + ": " + e.what());
  }
}

namespace {
/// manifest.json of a directory: what read_manifest reads back.
void write_manifest(const Layout& l, const InitOptions& o) {
  nlohmann::json j;
  j["station"] = o.station;
  j["domains"] = {o.domains.min, o.domains.max};
  j["days"] = o.days;
  j["antennas"] = o.antennas;
  write_atomic(l.manifest(), j.dump(1) + "\n");
}
}  // namespace

void issue_identity(const fs::path& dir, const std::string& identity, std::time_t not_before,
                    std::time_t not_after) {
  const Layout l(dir);
  InitOptions o = read_manifest(dir);
  grant_of(identity);  // an identity of a station
  if (!fs::exists(l.identity_ca_key()) || !fs::exists(l.permissions_ca_key()))
    throw SecurityError("the CA keys are not in " + (l.dir / "private").string() +
                        ": bring them back from where they are kept to issue or renew identities");
  auto id_ca = load_cert(l.identity_ca());
  auto id_ca_key = load_key(l.identity_ca_key());
  auto perm_ca = load_cert(l.permissions_ca());
  auto perm_ca_key = load_key(l.permissions_ca_key());
  auto key = new_key();
  auto cert = make_cert(key.get(), identity, "Meridian " + o.station, id_ca.get(), id_ca_key.get(),
                        not_before, not_after, false);
  const std::string perms =
      permissions_xml(identity, subject_of(identity, o.station), o.domains, not_before, not_after);
  // The key first, then the certificate, then the permissions: a process starting meanwhile sees a key
  // that does not match its certificate and is refused with that reason rather than with a wrong grant.
  write_atomic(l.key(identity), pem_of(key.get()), true);
  write_atomic(l.cert(identity), pem_of(cert.get()));
  write_atomic(l.permissions_text(identity), perms);
  write_atomic(l.permissions(identity), smime_sign(perms, perm_ca.get(), perm_ca_key.get()));
  // An antenna's first identity adds the antenna to the manifest, whose rotate renews all of them.
  if (const std::string antenna = antenna_of_identity(identity);
      !antenna.empty() && std::find(o.antennas.begin(), o.antennas.end(), antenna) == o.antennas.end()) {
    o.antennas.push_back(antenna);
    write_manifest(l, o);
  }
}

void init(const fs::path& dir, const InitOptions& options) {
  const Layout l(dir);
  if (fs::exists(l.manifest()))
    throw SecurityError(l.dir.string() +
                        " already holds a station's security (renew with meridianctl security "
                        "rotate, or remove the directory first)");
  if (options.days <= 0) throw SecurityError("--days must be positive");
  if (options.domains.min > options.domains.max) throw SecurityError("the domain range is empty");
  fs::create_directories(l.dir / "private");
  ::chmod((l.dir / "private").c_str(), 0700);
  const std::time_t now = std::time(nullptr);
  const std::time_t ca_end = now + 10LL * 365 * 86400;  // the CAs outlive many identity renewals
  const std::string org = "Meridian " + options.station;
  auto id_key = new_key();
  auto id_ca =
      make_cert(id_key.get(), "Meridian identity CA", org, nullptr, id_key.get(), now - 60, ca_end, true);
  auto perm_key = new_key();
  auto perm_ca = make_cert(perm_key.get(), "Meridian permissions CA", org, nullptr, perm_key.get(), now - 60,
                           ca_end, true);
  write_atomic(l.identity_ca_key(), pem_of(id_key.get()), true);
  write_atomic(l.identity_ca(), pem_of(id_ca.get()));
  write_atomic(l.permissions_ca_key(), pem_of(perm_key.get()), true);
  write_atomic(l.permissions_ca(), pem_of(perm_ca.get()));
  const std::string gov = governance_xml(options.domains);
  write_atomic(l.governance_text(), gov);
  write_atomic(l.governance(), smime_sign(gov, perm_ca.get(), perm_key.get()));
  write_manifest(l, options);
  for (const auto& id : identities(options.antennas))
    issue_identity(dir, id, now - 60, now + options.days * 86400LL);
}

std::vector<std::string> rotate(const fs::path& dir, int days, const std::vector<std::string>& only) {
  if (days <= 0) throw SecurityError("--days must be positive");
  std::vector<std::string> which = only.empty() ? identities(read_manifest(dir).antennas) : only;
  for (const auto& id : which) grant_of(id);  // all known before anything is replaced
  const std::time_t now = std::time(nullptr);
  for (const auto& id : which) issue_identity(dir, id, now - 60, now + days * 86400LL);
  return which;
}

std::vector<Revocation> revocations(const fs::path& dir) {
  const Layout l(dir);
  std::vector<Revocation> out;
  if (!fs::exists(l.crl())) return out;
  auto id_ca = load_cert(l.identity_ca());
  auto crl = load_crl(l.crl(), id_ca.get());
  const STACK_OF(X509_REVOKED)* list = X509_CRL_get_REVOKED(crl.get());
  for (int i = 0; i < sk_X509_REVOKED_num(list); ++i) {
    const X509_REVOKED* r = sk_X509_REVOKED_value(list, i);
    out.push_back(
        {serial_hex(X509_REVOKED_get0_serialNumber(r)), asn1_time(X509_REVOKED_get0_revocationDate(r))});
  }
  return out;
}

std::vector<Revocation> revoke(const fs::path& dir, const std::vector<std::string>& which) {
  const Layout l(dir);
  read_manifest(dir);
  if (which.empty()) throw SecurityError("name the identities to revoke");
  for (const auto& id : which) grant_of(id);  // all known before anything is written
  if (!fs::exists(l.identity_ca_key()))
    throw SecurityError("the identity CA's key is not in " + (l.dir / "private").string() +
                        ": bring it back from where it is kept to revoke a certificate");
  auto id_ca = load_cert(l.identity_ca());
  auto id_ca_key = load_key(l.identity_ca_key());
  Ptr<X509_CRL> crl;
  if (fs::exists(l.crl())) {
    // The list so far, expired or not (this revoke renews it); another CA's or an altered one is refused.
    try {
      crl = load_crl(l.crl(), id_ca.get(), /*check_expiry=*/false);
    } catch (const SecurityError& e) {
      throw SecurityError(std::string(e.what()) + "; move it away to start a new one");
    }
  } else {
    crl.reset(X509_CRL_new());
    if (!crl || !X509_CRL_set_version(crl.get(), 1) ||
        !X509_CRL_set_issuer_name(crl.get(), X509_get_subject_name(id_ca.get())))
      fail("cannot make a revocation list");
  }
  const std::time_t now = std::time(nullptr);
  Ptr<ASN1_TIME> when(ASN1_TIME_set(nullptr, now));
  std::vector<Revocation> out;
  for (const auto& id : which) {
    auto cert = load_cert(l.cert(id));
    X509_REVOKED* listed = nullptr;
    if (X509_CRL_get0_by_cert(crl.get(), &listed, cert.get()) == 1) continue;
    X509_REVOKED* r = X509_REVOKED_new();
    if (!r || !X509_REVOKED_set_serialNumber(r, X509_get_serialNumber(cert.get())) ||
        !X509_REVOKED_set_revocationDate(r, when.get()) || !X509_CRL_add0_revoked(crl.get(), r)) {
      X509_REVOKED_free(r);
      fail("cannot revoke the certificate of " + id);
    }
    out.push_back({serial_hex(X509_get_serialNumber(cert.get())), now});
  }
  // Valid as long as the CA: a list that expired would make the plugins refuse every identity.
  if (!X509_CRL_set1_lastUpdate(crl.get(), when.get()) ||
      !X509_CRL_set1_nextUpdate(crl.get(), X509_get0_notAfter(id_ca.get())) || !X509_CRL_sort(crl.get()) ||
      !X509_CRL_sign(crl.get(), id_ca_key.get(), EVP_sha256()))
    fail("cannot sign the revocation list");
  Ptr<BIO> b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509_CRL(b.get(), crl.get())) fail("cannot write the revocation list");
  write_atomic(l.crl(), bio_text(b.get()));
  return out;
}

void check_identity(const fs::path& dir, const std::string& identity) {
  const Layout l(dir);
  const InitOptions o = read_manifest(dir);
  for (const auto& p : {l.identity_ca(), l.permissions_ca(), l.governance(), l.cert(identity),
                        l.key(identity), l.permissions(identity)})
    if (!fs::exists(p))
      throw SecurityError("identity '" + identity + "': " + p.string() +
                          " is missing (meridianctl security init " + "or rotate makes it)");
  auto id_ca = load_cert(l.identity_ca());
  auto perm_ca = load_cert(l.permissions_ca());
  auto cert = load_cert(l.cert(identity));
  auto key = load_key(l.key(identity));
  // The certificate: issued by this station's identity CA and valid now.
  Ptr<X509_STORE> store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), id_ca.get());
  Ptr<X509_STORE_CTX> ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
  if (X509_verify_cert(ctx.get()) != 1) {
    const int err = X509_STORE_CTX_get_error(ctx.get());
    std::string why = X509_verify_cert_error_string(err);
    if (err == X509_V_ERR_CERT_HAS_EXPIRED)
      why = "it expired on " + iso(asn1_time(X509_get0_notAfter(cert.get()))) +
            " UTC (renew: meridianctl security rotate)";
    else if (err == X509_V_ERR_CERT_NOT_YET_VALID)
      why = "it is not valid before " + iso(asn1_time(X509_get0_notBefore(cert.get()))) + " UTC";
    else if (err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY ||
             err == X509_V_ERR_CERT_SIGNATURE_FAILURE || err == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT ||
             err == X509_V_ERR_DEPTH_ZERO_SELF_SIGNED_CERT)
      why = "it was not issued by this station's identity CA " + l.identity_ca().string() + " (" + why + ")";
    ERR_clear_error();
    throw SecurityError("identity '" + identity + "': certificate " + l.cert(identity).string() + ": " + why);
  }
  if (fs::exists(l.crl())) {
    auto crl = load_crl(l.crl(), id_ca.get());
    X509_REVOKED* r = nullptr;
    if (X509_CRL_get0_by_cert(crl.get(), &r, cert.get()) == 1)
      throw SecurityError("identity '" + identity + "': certificate " + l.cert(identity).string() +
                          " (serial " + serial_hex(X509_get_serialNumber(cert.get())) + ") was revoked on " +
                          iso(asn1_time(X509_REVOKED_get0_revocationDate(r))) +
                          " UTC (issue a new one: meridianctl security rotate --only " + identity + ")");
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    throw SecurityError("identity '" + identity + "': key " + l.key(identity).string() +
                        " is not the key of its certificate " + l.cert(identity).string());
  }
  // The documents: signed by the permissions CA, and the grant is this certificate's, valid now.
  smime_verify(l.governance(), perm_ca.get(), "governance");
  const std::string perms = smime_verify(l.permissions(identity), perm_ca.get(), "permissions");
  const std::string subject = between(perms, "<subject_name>", "</subject_name>");
  const std::string cert_subject = subject_rfc2253(cert.get());
  // RFC 2253 prints the certificate's attributes last first; the grant names them first first.
  const auto attrs = [](std::string s) {
    std::vector<std::string> v;
    std::stringstream ss(s);
    for (std::string a; std::getline(ss, a, ',');) v.push_back(a.substr(a.find_first_not_of(' ')));
    std::sort(v.begin(), v.end());
    return v;
  };
  if (attrs(subject) != attrs(cert_subject))
    throw SecurityError("identity '" + identity + "': permissions " + l.permissions(identity).string() +
                        " grant '" + subject + "', not the certificate's subject '" + cert_subject + "'");
  const std::time_t now = std::time(nullptr);
  const std::time_t nb = parse_iso(between(perms, "<not_before>", "</not_before>"));
  const std::time_t na = parse_iso(between(perms, "<not_after>", "</not_after>"));
  if (now < nb || now > na)
    throw SecurityError("identity '" + identity + "': permissions " + l.permissions(identity).string() +
                        " are valid from " + iso(nb) + " to " + iso(na) + " UTC, not now");
}

std::vector<std::pair<std::string, std::string>> participant_properties(const fs::path& dir,
                                                                        const std::string& identity) {
  const Layout l(dir);
  const auto file = [](const fs::path& p) { return "file://" + p.string(); };
  std::vector<std::pair<std::string, std::string>> props = {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", file(l.identity_ca())},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", file(l.cert(identity))},
      {"dds.sec.auth.builtin.PKI-DH.private_key", file(l.key(identity))},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", file(l.permissions_ca())},
      {"dds.sec.access.builtin.Access-Permissions.governance", file(l.governance())},
      {"dds.sec.access.builtin.Access-Permissions.permissions", file(l.permissions(identity))},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  // The plugin then checks every peer's certificate (and its own) against the list.
  if (fs::exists(l.crl())) props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_crl", file(l.crl()));
  return props;
}

std::time_t certificate_not_after(const fs::path& cert) {
  auto c = load_cert(cert);
  return asn1_time(X509_get0_notAfter(c.get()));
}

}  // namespace meridian::security
