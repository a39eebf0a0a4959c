// DDS Security for a station: the identities, the governance and the per-identity permissions generated
// from the topic catalogue, the certificates and signatures (OpenSSL), the participant properties that
// turn Fast DDS's built-in plugins on (PKI-DH, Access-Permissions, AES-GCM-GMAC), and the check a process
// makes of its own credentials before it opens a participant, so that a bad file is refused with the
// reason rather than as a participant that silently matches no one. docs/security.md says what is
// protected how and why.
#pragma once
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace meridian::security {

class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The identities of a station: one per process that opens a participant (the catalogue's processes
/// except meridianctl), then "operator" and "observer" for people and outside tools; and, for each of
/// `antennas` (a station of several), one per process that serves one antenna, "meridian-servo.east",
/// whose grant holds only that antenna's DDS partition.
std::vector<std::string> identities(const std::vector<std::string>& antennas = {});
inline constexpr const char* kOperator = "operator";
inline constexpr const char* kObserver = "observer";

/// Whether a process serves one antenna of a station of several (and has an identity per antenna): the
/// services and the console, not the launcher, the discovery servers, the recorder or the runner.
bool serves_one_antenna(const std::string& binary);

/// The identity a participant named `name` uses: "meridian-discovery@ops" is "meridian-discovery"; with
/// `antenna` (a process of one antenna of a station of several) "meridian-servo" is "meridian-servo.east".
std::string identity_of_name(const std::string& name, const std::string& antenna = "");

/// The topics an identity may publish and subscribe, from the topic catalogue: a process exactly what the
/// catalogue says it writes and reads (the scenario runner, a tool, may read every topic); operator
/// publishes the operator's commands (never meridian/hw/*) and reads every topic; observer reads the
/// telemetry and state classes only. Every identity may use every DDS partition ("*") but an antenna's:
/// "meridian-servo.east" publishes in "east" and the default partition and subscribes in "east" only
/// (dds/participant.hpp), so that a process of one antenna can neither command nor hear another antenna.
/// Throws SecurityError for an unknown identity.
struct Grant {
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
  std::vector<std::string> publish_partitions{"*"};
  std::vector<std::string> subscribe_partitions{"*"};
};
Grant grant_of(const std::string& identity);

/// The DDS domains a security directory's documents cover.
struct Domains {
  std::uint32_t min = 0;
  std::uint32_t max = 0;
};

/// The X.509 subject of an identity's certificate, RFC 2253 (as the permissions document names it).
std::string subject_of(const std::string& identity, const std::string& station);

/// The governance document (unsigned XML): unauthenticated participants refused, discovery and liveliness
/// signed, every topic access-controlled both ways, its submessages signed and its payload encrypted.
std::string governance_xml(const Domains& domains);
/// An identity's permissions document (unsigned XML); `not_before`/`not_after` its grant's validity.
std::string permissions_xml(const std::string& identity, const std::string& subject, const Domains& domains,
                            std::time_t not_before, std::time_t not_after);

/// The layout of a security directory (all paths absolute after `Layout(dir)`).
struct Layout {
  explicit Layout(const std::filesystem::path& dir);
  std::filesystem::path dir;
  std::filesystem::path manifest() const { return dir / "manifest.json"; }
  std::filesystem::path identity_ca() const { return dir / "identity_ca.pem"; }
  std::filesystem::path permissions_ca() const { return dir / "permissions_ca.pem"; }
  std::filesystem::path identity_ca_key() const { return dir / "private" / "identity_ca.key"; }
  std::filesystem::path permissions_ca_key() const { return dir / "private" / "permissions_ca.key"; }
  std::filesystem::path governance() const { return dir / "governance.p7s"; }
  std::filesystem::path governance_text() const { return dir / "governance.xml"; }
  std::filesystem::path identity_dir(const std::string& id) const { return dir / "identities" / id; }
  std::filesystem::path cert(const std::string& id) const { return identity_dir(id) / "cert.pem"; }
  std::filesystem::path key(const std::string& id) const { return identity_dir(id) / "key.pem"; }
  std::filesystem::path permissions(const std::string& id) const {
    return identity_dir(id) / "permissions.p7s";
  }
  std::filesystem::path permissions_text(const std::string& id) const {
    return identity_dir(id) / "permissions.xml";
  }
  /// The identity CA's revocation list (X.509 CRL, PEM); absent until an identity is revoked.
  std::filesystem::path crl() const { return dir / "identity_crl.pem"; }
};

struct InitOptions {
  std::string station;  // the station's name (in every subject)
  Domains domains;
  int days = 365;                     // identities' and grants' validity
  std::vector<std::string> antennas;  // a station of several: the antennas with identities of their own
};

/// Creates a security directory: an identity CA and a permissions CA (ECDSA P-256, SHA-256), every
/// identity's key and certificate, the governance and each identity's permissions, signed (S/MIME) by the
/// permissions CA, and manifest.json with the options. Refuses a directory that already holds one.
void init(const std::filesystem::path& dir, const InitOptions& options);

/// Renews identities (all of the manifest's antennas when `only` is empty): a new key, certificate and signed
/// permissions for each, valid `days` from now, under the same CAs (running participants keep their sessions;
/// each picks its new identity up when it next starts). Files are replaced atomically. Returns the identities
/// renewed.
std::vector<std::string> rotate(const std::filesystem::path& dir, int days,
                                const std::vector<std::string>& only = {});

/// A certificate the revocation list holds: its serial (hex) and when it was revoked.
struct Revocation {
  std::string serial;
  std::time_t at = 0;
};

/// Revokes the current certificate of each identity: its serial goes into the identity CA's revocation
/// list (signed by the CA, valid as long as the CA), which every participant presents to the PKI-DH plugin
/// from its next start, so that a certificate that was lost or leaked authenticates to none of them. The
/// identity is usable again once it is issued anew (rotate). Returns the certificates revoked (one already
/// on the list is not listed again).
std::vector<Revocation> revoke(const std::filesystem::path& dir, const std::vector<std::string>& identities);

/// The directory's revocation list (empty without one); throws SecurityError when it is not signed by
/// the directory's identity CA or has expired.
std::vector<Revocation> revocations(const std::filesystem::path& dir);

/// Issues one identity's key and certificate under the directory's identity CA with the given validity,
/// and its permissions signed by the permissions CA (init and rotate use it; tests make expired ones). An
/// identity of an antenna the manifest does not list yet adds the antenna to it (a station's new antenna
/// gets its identities from `rotate --only`, without new CAs).
void issue_identity(const std::filesystem::path& dir, const std::string& identity, std::time_t not_before,
                    std::time_t not_after);

/// Checks the credentials `identity` would present, as the plugins will, and throws SecurityError naming
/// the file and what is wrong: missing, a certificate not issued by the directory's identity CA, expired
/// or not yet valid, a key that is not the certificate's, a governance or permissions document whose
/// signature fails against the permissions CA (altered after signing, or signed by another CA), a grant
/// for another subject or outside its validity, a certificate the revocation list holds, a revocation list
/// not signed by the identity CA or expired.
void check_identity(const std::filesystem::path& dir, const std::string& identity);

/// The participant properties that turn security on for `identity` (the built-in plugins and their files).
std::vector<std::pair<std::string, std::string>> participant_properties(const std::filesystem::path& dir,
                                                                        const std::string& identity);

/// The manifest's options (station, domains, days, antennas) of a security directory.
InitOptions read_manifest(const std::filesystem::path& dir);

/// Expiry of an identity's certificate (for `meridianctl security status`).
std::time_t certificate_not_after(const std::filesystem::path& cert);

}  // namespace meridian::security
