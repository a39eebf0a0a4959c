// meridianctl security: make a station's security directory, renew and revoke its identities, show their
// state.
#pragma once
#include <string>
#include <vector>

namespace meridian::tools {

struct SecurityAsk {
  std::string station_path;
  std::string out;                      // init: the directory (default: the station file's security.dir)
  std::string domains;                  // init: "N", "MIN-MAX" or "any" (default: the station file's domain)
  int days = 365;                       // init, rotate: identities' validity
  std::vector<std::string> identities;  // rotate: only these (default: all); revoke: these
  bool json = false;                    // status
};
int security_init(const SecurityAsk& ask);
int security_rotate(const SecurityAsk& ask);
int security_revoke(const SecurityAsk& ask);
int security_status(const SecurityAsk& ask);

}  // namespace meridian::tools
