// Mean element sets for SGP4/SDP4: two- and three-line TLEs and CelesTrak's OMM (CSV and XML). Every
// refusal names the file, the line, the column where it can and the field. Pure.
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

namespace meridian::astro {

class ElementsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One element set as SGP4 takes it. Angles in degrees as published; mean motion in revolutions per day
/// (Kozai, as TLEs carry it); epoch as the TLE's two-digit year and day of year, and as a UTC Julian date.
struct ElementSet {
  std::string name;              // line 0 or OBJECT_NAME, may be empty
  std::string satnum;            // catalogue number as written (5 digits, or Alpha-5)
  long norad = 0;                // numeric catalogue number (Alpha-5 decoded)
  char classification = 'U';
  std::string intl_designator;   // e.g. "98067A"
  int epoch_year = 0;            // four digits
  double epoch_day = 0;          // day of year with fraction, 1.0 = Jan 1 0h
  double epoch_jd_utc = 0;       // Julian date (UTC) of the epoch
  double ndot_rev_day2 = 0;      // first derivative of mean motion / 2, rev/day^2
  double nddot_rev_day3 = 0;     // second derivative / 6, rev/day^3
  double bstar = 0;              // 1 / Earth radii
  int ephemeris_type = 0;
  long element_number = 0;
  double inclination_deg = 0;
  double raan_deg = 0;
  double eccentricity = 0;
  double arg_perigee_deg = 0;
  double mean_anomaly_deg = 0;
  double mean_motion_rev_day = 0;
  long rev_number = 0;
  std::string trailing;          // text after column 69 of line 2 (the verification set's start/stop/step)
};

struct TleOptions {
  bool require_checksum = true;  // a wrong checksum digit is an error
  bool allow_trailing = false;   // text after column 69 is kept in `trailing` instead of refused
};

/// Parses a file of TLEs, two- or three-line, '#' comments and blank lines allowed. Throws ElementsError
/// "file:line:col: field: reason". Start-up only.
std::vector<ElementSet> parse_tle(const std::string& name, const std::string& text, const TleOptions& options = {});
std::vector<ElementSet> load_tle(const std::string& path, const TleOptions& options = {});
/// CelesTrak OMM as CSV (with its header line) or XML (CCSDS NDM/XML).
std::vector<ElementSet> parse_omm(const std::string& name, const std::string& text);
std::vector<ElementSet> load_omm(const std::string& path);

/// The TLE checksum of a line's first 68 columns: digits summed, each '-' counts one, modulo 10.
int tle_checksum(const std::string& line);

}  // namespace meridian::astro
