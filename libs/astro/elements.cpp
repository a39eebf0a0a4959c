// TLE and OMM parsers.
#include "astro/elements.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace meridian::astro {

namespace {

[[noreturn]] void fail(const std::string& file, int line, int col, const std::string& field,
                       const std::string& why) {
  throw ElementsError(file + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + field + ": " +
                      why);
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

double julian_date(int year, double day_of_year) {
  // Julian date of Jan 0.0 of `year` (Gregorian), plus the day of year.
  const int y = year - 1, a = y / 100, b = 2 - a + a / 4;
  const double jd_jan0 = std::floor(365.25 * (y + 4716)) + std::floor(30.6001 * 14) + 1 + b - 1524.5 - 1.0;
  return jd_jan0 + day_of_year;
}

// Columns are 1-based and inclusive, as the format is documented.
struct Line {
  const std::string& file;
  int number;
  const std::string& text;
  std::string cols(int from, int to) const {
    if (static_cast<int>(text.size()) < to)
      fail(file, number, from, "line",
           "truncated: needs " + std::to_string(to) + " columns, has " + std::to_string(text.size()));
    return text.substr(static_cast<std::size_t>(from - 1), static_cast<std::size_t>(to - from + 1));
  }
  double number_at(int from, int to, const std::string& field, bool implied_decimal = false) const {
    std::string s = trim(cols(from, to));
    if (s.empty()) fail(file, number, from, field, "blank");
    if (implied_decimal) s = "." + s;
    for (char c : s) {
      if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+')) {
        fail(file, number, from, field, "not a number: '" + s + "'");
      }
    }
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(s, &used);
    } catch (const std::exception&) {
      fail(file, number, from, field, "not a number: '" + s + "'");
    }
    if (used != s.size() || !std::isfinite(v)) fail(file, number, from, field, "not a number: '" + s + "'");
    return v;
  }
  // "Assumed decimal point" exponent fields: " 12345-3" = 0.12345e-3, "-11606-4", " 00000+0".
  double exponent_at(int from, int to, const std::string& field) const {
    const std::string raw = cols(from, to);
    std::string s = trim(raw);
    if (s.empty()) return 0.0;
    double sign = 1.0;
    if (s[0] == '-' || s[0] == '+') {
      sign = s[0] == '-' ? -1.0 : 1.0;
      s = s.substr(1);
    }
    const auto e = s.find_last_of("+-");
    if (e == std::string::npos || e == 0)
      fail(file, number, from, field, "expected mantissa and signed exponent, got '" + trim(raw) + "'");
    const std::string mant = s.substr(0, e), ex = s.substr(e);
    for (char c : mant) {
      if (!std::isdigit(static_cast<unsigned char>(c)))
        fail(file, number, from, field, "mantissa is not digits: '" + trim(raw) + "'");
    }
    if (ex.size() != 2 || !std::isdigit(static_cast<unsigned char>(ex[1])))
      fail(file, number, from, field, "exponent is not one digit: '" + trim(raw) + "'");
    return sign * std::stod("0." + mant) * std::pow(10.0, std::stoi(ex));
  }
};

long decode_satnum(const std::string& file, int line, const std::string& s) {
  const std::string t = trim(s);
  if (t.empty()) fail(file, line, 3, "satnum", "blank");
  if (std::isalpha(static_cast<unsigned char>(t[0]))) {
    // Alpha-5: A=10 .. Z=33, I and O skipped.
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(t[0])));
    if (c == 'I' || c == 'O') fail(file, line, 3, "satnum", "Alpha-5 does not use I or O");
    int v = c - 'A' + 10;
    if (c > 'I') --v;
    if (c > 'O') --v;
    // A letter and four digits, the whole field (a lone letter once reached std::stol and threw past the
    // parser: found by tle_fuzz).
    bool digits = t.size() == 5;
    for (std::size_t i = 1; i < t.size(); ++i)
      digits = digits && std::isdigit(static_cast<unsigned char>(t[i]));
    if (!digits) fail(file, line, 3, "satnum", "Alpha-5 is a letter and four digits, not '" + t + "'");
    return v * 10000L + std::stol(t.substr(1));
  }
  for (char c : t) {
    if (!std::isdigit(static_cast<unsigned char>(c)))
      fail(file, line, 3, "satnum", "not a catalogue number: '" + t + "'");
  }
  return std::stol(t);
}

// Ranges of the mean elements. TLE errors point at the field's column; OMM errors name the OMM field.
void check_ranges(const std::string& file, int line, const ElementSet& e, bool omm) {
  struct Field {
    int col;
    const char* tle;
    const char* omm;
  };
  auto bad = [&](const Field& f, const char* why) {
    fail(file, line, omm ? 1 : f.col, omm ? f.omm : f.tle, why);
  };
  if (e.inclination_deg < 0 || e.inclination_deg > 180)
    bad({9, "inclination", "INCLINATION"}, "outside [0, 180] degrees");
  if (e.raan_deg < 0 || e.raan_deg >= 360) bad({18, "raan", "RA_OF_ASC_NODE"}, "outside [0, 360) degrees");
  if (e.eccentricity < 0 || e.eccentricity >= 1) bad({27, "eccentricity", "ECCENTRICITY"}, "outside [0, 1)");
  if (e.arg_perigee_deg < 0 || e.arg_perigee_deg >= 360)
    bad({35, "arg_perigee", "ARG_OF_PERICENTER"}, "outside [0, 360) degrees");
  if (e.mean_anomaly_deg < 0 || e.mean_anomaly_deg >= 360)
    bad({44, "mean_anomaly", "MEAN_ANOMALY"}, "outside [0, 360) degrees");
  if (!(e.mean_motion_rev_day > 0) || e.mean_motion_rev_day > 20) {
    bad({53, "mean_motion", "MEAN_MOTION"}, "outside (0, 20] revolutions per day");
  }
}

ElementSet parse_pair(const std::string& file, int n1, const std::string& l1, int n2, const std::string& l2,
                      const TleOptions& opt) {
  const Line a{file, n1, l1}, b{file, n2, l2};
  for (const Line* l : {&a, &b}) {
    if (static_cast<int>(l->text.size()) < 69)
      fail(file, l->number, static_cast<int>(l->text.size()) + 1, "line",
           "truncated: a TLE line has 69 columns, this has " + std::to_string(l->text.size()));
    if (static_cast<int>(l->text.size()) > 69 && !(opt.allow_trailing && l == &b))
      fail(file, l->number, 70, "line", "longer than 69 columns");
    const int want = l->text[68] - '0';
    if (!std::isdigit(static_cast<unsigned char>(l->text[68])))
      fail(file, l->number, 69, "checksum", "not a digit");
    const int got = tle_checksum(l->text);
    if (opt.require_checksum && want != got)
      fail(file, l->number, 69, "checksum",
           "is " + std::to_string(want) + ", the line sums to " + std::to_string(got));
  }
  if (l1[0] != '1') fail(file, n1, 1, "line_number", "line 1 must start with '1'");
  if (l2[0] != '2') fail(file, n2, 1, "line_number", "line 2 must start with '2'");
  for (int c : {2, 9, 18, 33, 44, 53, 62, 64}) {
    if (l1[static_cast<std::size_t>(c - 1)] != ' ')
      fail(file, n1, c, "line", "column " + std::to_string(c) + " must be blank");
  }
  for (int c : {2, 8, 17, 26, 34, 43, 52}) {
    if (l2[static_cast<std::size_t>(c - 1)] != ' ')
      fail(file, n2, c, "line", "column " + std::to_string(c) + " must be blank");
  }
  ElementSet e;
  e.satnum = trim(a.cols(3, 7));
  e.norad = decode_satnum(file, n1, a.cols(3, 7));
  if (decode_satnum(file, n2, b.cols(3, 7)) != e.norad)
    fail(file, n2, 3, "satnum", "differs from line 1's " + e.satnum);
  e.classification = l1[7];
  e.intl_designator = trim(a.cols(10, 17));
  const double yy = a.number_at(19, 20, "epoch_year");
  e.epoch_year = static_cast<int>(yy) < 57 ? 2000 + static_cast<int>(yy) : 1900 + static_cast<int>(yy);
  e.epoch_day = a.number_at(21, 32, "epoch_day");
  const bool leap = (e.epoch_year % 4 == 0 && e.epoch_year % 100 != 0) || e.epoch_year % 400 == 0;
  if (e.epoch_day < 1.0 || e.epoch_day >= (leap ? 367.0 : 366.0))
    fail(file, n1, 21, "epoch_day", "outside the days of " + std::to_string(e.epoch_year));
  e.epoch_jd_utc = julian_date(e.epoch_year, e.epoch_day);
  e.ndot_rev_day2 = a.number_at(34, 43, "ndot");
  e.nddot_rev_day3 = a.exponent_at(45, 52, "nddot");
  e.bstar = a.exponent_at(54, 61, "bstar");
  const std::string eph = trim(a.cols(63, 63));
  e.ephemeris_type = eph.empty() ? 0 : static_cast<int>(a.number_at(63, 63, "ephemeris_type"));
  const std::string elnum = trim(a.cols(65, 68));
  e.element_number = elnum.empty() ? 0 : static_cast<long>(a.number_at(65, 68, "element_number"));
  e.inclination_deg = b.number_at(9, 16, "inclination");
  e.raan_deg = b.number_at(18, 25, "raan");
  e.eccentricity = b.number_at(27, 33, "eccentricity", true);
  e.arg_perigee_deg = b.number_at(35, 42, "arg_perigee");
  e.mean_anomaly_deg = b.number_at(44, 51, "mean_anomaly");
  e.mean_motion_rev_day = b.number_at(53, 63, "mean_motion");
  const std::string rev = trim(b.cols(64, 68));
  e.rev_number = rev.empty() ? 0 : static_cast<long>(b.number_at(64, 68, "rev_number"));
  if (l2.size() > 69) e.trailing = trim(l2.substr(69));
  check_ranges(file, n2, e, false);
  return e;
}

}  // namespace

int tle_checksum(const std::string& line) {
  int sum = 0;
  for (std::size_t i = 0; i < std::min<std::size_t>(68, line.size()); ++i) {
    const char c = line[i];
    if (std::isdigit(static_cast<unsigned char>(c))) sum += c - '0';
    if (c == '-') sum += 1;
  }
  return sum % 10;
}

std::vector<ElementSet> parse_tle(const std::string& file, const std::string& text, const TleOptions& opt) {
  std::vector<ElementSet> out;
  std::istringstream in(text);
  std::string raw, name;
  int number = 0, name_line = 0;
  std::string pending1;
  int pending1_line = 0;
  while (std::getline(in, raw)) {
    ++number;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    if (trim(raw).empty() || raw[0] == '#') continue;
    if (raw.rfind("1 ", 0) == 0 && pending1.empty()) {
      pending1 = raw;
      pending1_line = number;
      continue;
    }
    if (raw.rfind("2 ", 0) == 0 && !pending1.empty()) {
      ElementSet e = parse_pair(file, pending1_line, pending1, number, raw, opt);
      if (name_line == pending1_line - 1) e.name = name;
      out.push_back(e);
      pending1.clear();
      continue;
    }
    if (!pending1.empty())
      fail(file, number, 1, "line_number",
           "line 2 of the element set begun at line " + std::to_string(pending1_line) +
               " must start with '2'");
    if (raw.rfind("2 ", 0) == 0) fail(file, number, 1, "line_number", "line 2 without a line 1 before it");
    // A title line (three-line format); "0 " prefixes are CelesTrak's.
    name = trim(raw.rfind("0 ", 0) == 0 ? raw.substr(2) : raw);
    if (name.size() > 24) fail(file, number, 25, "name", "title lines have at most 24 characters");
    name_line = number;
  }
  if (!pending1.empty())
    fail(file, number + 1, 1, "line_number",
         "line 1 at line " + std::to_string(pending1_line) + " has no line 2");
  if (out.empty()) fail(file, number + 1, 1, "file", "no element set");
  return out;
}

std::vector<ElementSet> load_tle(const std::string& path, const TleOptions& opt) {
  std::ifstream in(path);
  if (!in) throw ElementsError(path + ":1:1: file: cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_tle(path, ss.str(), opt);
}

namespace {

// OMM epochs: "2026-12-13T19:00:00.123456" (UTC).
void set_epoch(const std::string& file, int line, const std::string& text, ElementSet& e) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0;
  double s = 0;
  if (std::sscanf(text.c_str(), "%d-%d-%dT%d:%d:%lf", &y, &mo, &d, &h, &mi, &s) != 6 || mo < 1 || mo > 12 ||
      d < 1 || d > 31 || h > 23 || mi > 59 || s < 0 || s >= 61) {
    fail(file, line, 1, "EPOCH", "not an ISO 8601 time: '" + text + "'");
  }
  static const int cum[] = {0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334};
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  e.epoch_year = y;
  e.epoch_day = cum[mo - 1] + (leap && mo > 2 ? 1 : 0) + d + (h + (mi + s / 60.0) / 60.0) / 24.0;
  e.epoch_jd_utc = julian_date(y, e.epoch_day);
}

double omm_number(const std::string& file, int line, const std::string& field, const std::string& text) {
  const std::string t = trim(text);
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(t, &used);
  } catch (const std::exception&) {
    fail(file, line, 1, field, "not a number: '" + t + "'");
  }
  if (used != t.size() || !std::isfinite(v)) fail(file, line, 1, field, "not a number: '" + t + "'");
  return v;
}

ElementSet from_fields(const std::string& file, int line, const std::map<std::string, std::string>& f) {
  auto get = [&](const char* k) -> const std::string& {
    const auto it = f.find(k);
    if (it == f.end()) fail(file, line, 1, k, "missing");
    return it->second;
  };
  auto opt_num = [&](const char* k, double dflt) {
    const auto it = f.find(k);
    return (it == f.end() || trim(it->second).empty()) ? dflt : omm_number(file, line, k, it->second);
  };
  // A whole number within [lo, hi], checked before it is converted (a value beyond `long` has no
  // conversion).
  auto whole = [&](const char* k, double v, double lo, double hi) {
    if (v != std::floor(v) || v < lo || v > hi)
      fail(file, line, 1, k,
           "must be a whole number from " + std::to_string(static_cast<long>(lo)) + " to " +
               std::to_string(static_cast<long>(hi)));
    return static_cast<long>(v);
  };
  ElementSet e;
  const auto n = f.find("OBJECT_NAME");
  if (n != f.end()) e.name = trim(n->second);
  const auto id = f.find("OBJECT_ID");
  if (id != f.end()) e.intl_designator = trim(id->second);
  set_epoch(file, line, trim(get("EPOCH")), e);
  e.mean_motion_rev_day = omm_number(file, line, "MEAN_MOTION", get("MEAN_MOTION"));
  e.eccentricity = omm_number(file, line, "ECCENTRICITY", get("ECCENTRICITY"));
  e.inclination_deg = omm_number(file, line, "INCLINATION", get("INCLINATION"));
  e.raan_deg = omm_number(file, line, "RA_OF_ASC_NODE", get("RA_OF_ASC_NODE"));
  e.arg_perigee_deg = omm_number(file, line, "ARG_OF_PERICENTER", get("ARG_OF_PERICENTER"));
  e.mean_anomaly_deg = omm_number(file, line, "MEAN_ANOMALY", get("MEAN_ANOMALY"));
  // OMM allows nine digits for the catalogue number (TLE's Alpha-5 reaches 339999).
  e.norad = whole("NORAD_CAT_ID", omm_number(file, line, "NORAD_CAT_ID", get("NORAD_CAT_ID")), 1, 999999999);
  e.satnum = std::to_string(e.norad);
  e.bstar = opt_num("BSTAR", 0);
  e.ndot_rev_day2 = opt_num("MEAN_MOTION_DOT", 0);
  e.nddot_rev_day3 = opt_num("MEAN_MOTION_DDOT", 0);
  e.ephemeris_type = static_cast<int>(whole("EPHEMERIS_TYPE", opt_num("EPHEMERIS_TYPE", 0), 0, 9));
  e.element_number = whole("ELEMENT_SET_NO", opt_num("ELEMENT_SET_NO", 0), 0, 999999999);
  e.rev_number = whole("REV_AT_EPOCH", opt_num("REV_AT_EPOCH", 0), 0, 999999999);
  const auto c = f.find("CLASSIFICATION_TYPE");
  if (c != f.end() && !trim(c->second).empty()) e.classification = trim(c->second)[0];
  check_ranges(file, line, e, true);
  return e;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char ch : line) {
    if (ch == '"') {
      quoted = !quoted;
    } else if (ch == ',' && !quoted) {
      out.push_back(cur);
      cur.clear();
    } else if (ch != '\r') {
      cur += ch;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

std::vector<ElementSet> parse_omm(const std::string& file, const std::string& text) {
  std::vector<ElementSet> out;
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '<') {
    // XML: one <segment> per object; fields are the leaf elements by name.
    std::size_t pos = 0;
    int line = 1;
    auto line_at = [&](std::size_t p) {
      return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(p), '\n'));
    };
    while ((pos = text.find("<segment", pos)) != std::string::npos) {
      const auto end = text.find("</segment>", pos);
      line = line_at(pos);
      if (end == std::string::npos) fail(file, line, 1, "segment", "not closed");
      std::map<std::string, std::string> f;
      std::size_t p = pos;
      while ((p = text.find('<', p + 1)) != std::string::npos && p < end) {
        if (text[p + 1] == '/' || text[p + 1] == '?' || text[p + 1] == '!') continue;
        const auto close = text.find('>', p);
        if (close == std::string::npos) fail(file, line_at(p), 1, "xml", "tag not closed");
        std::string tag = text.substr(p + 1, close - p - 1);
        tag = tag.substr(0, tag.find_first_of(" \t/"));
        const auto endtag = text.find("</" + tag + ">", close);
        if (endtag == std::string::npos || endtag > end) continue;
        const std::string inner = text.substr(close + 1, endtag - close - 1);
        if (inner.find('<') == std::string::npos) f[tag] = inner;
      }
      out.push_back(from_fields(file, line, f));
      pos = end;
    }
    if (out.empty()) fail(file, 1, 1, "xml", "no <segment> with mean elements");
    return out;
  }
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  std::vector<std::string> header;
  while (std::getline(in, raw)) {
    ++line;
    if (trim(raw).empty()) continue;
    const auto cells = split_csv(raw);
    if (header.empty()) {
      header = cells;
      for (auto& h : header) h = trim(h);
      if (std::find(header.begin(), header.end(), "EPOCH") == header.end())
        fail(file, line, 1, "header", "CSV OMM needs a header line naming EPOCH, MEAN_MOTION, ...");
      continue;
    }
    if (cells.size() != header.size())
      fail(file, line, 1, "row",
           "has " + std::to_string(cells.size()) + " fields, the header " + std::to_string(header.size()));
    std::map<std::string, std::string> f;
    for (std::size_t i = 0; i < header.size(); ++i) f[header[i]] = cells[i];
    out.push_back(from_fields(file, line, f));
  }
  if (out.empty()) fail(file, line + 1, 1, "file", "no element set");
  return out;
}

std::vector<ElementSet> load_omm(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ElementsError(path + ":1:1: file: cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_omm(path, ss.str());
}

}  // namespace meridian::astro
