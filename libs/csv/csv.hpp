// RFC 4180 CSV: a writer that quotes what needs quoting (commas, quotes, line breaks), and a reader of the
// same, so that a target name with a comma cannot shift a column.
#pragma once
#include <cstdint>
#include <istream>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace meridian::csv {

/// One field as RFC 4180 writes it: quoted, with quotes doubled, when it holds , " CR or LF.
std::string field(std::string_view text);

/// Writes rows ending in CRLF. Numbers: doubles with 12 significant digits, integers exactly.
class Writer {
 public:
  explicit Writer(std::ostream& out) : out_(out) {}
  Writer& operator<<(std::string_view text);
  Writer& operator<<(const std::string& text) { return *this << std::string_view(text); }
  Writer& operator<<(const char* text) { return *this << std::string_view(text); }
  Writer& operator<<(double v);
  Writer& operator<<(bool v);
  Writer& operator<<(std::int64_t v);
  Writer& operator<<(std::uint64_t v);
  Writer& operator<<(int v) { return *this << static_cast<std::int64_t>(v); }
  /// Ends the row.
  void end();
  /// A whole row of text fields.
  void row(const std::vector<std::string>& fields);

 private:
  void sep();
  std::ostream& out_;
  bool first_ = true;
};

/// Reads one record (which may span lines inside quotes); false at the end of the input. Accepts LF and
/// CRLF line ends.
bool read_record(std::istream& in, std::vector<std::string>& fields);

/// A whole file with its header: cells by column name.
struct Table {
  std::vector<std::string> header;
  std::map<std::string, std::size_t> col;
  std::vector<std::vector<std::string>> rows;
  const std::string& str(std::size_t r, const std::string& c) const { return rows.at(r).at(col.at(c)); }
  double num(std::size_t r, const std::string& c) const { return std::stod(str(r, c)); }
};
Table read_table(std::istream& in);

}  // namespace meridian::csv
