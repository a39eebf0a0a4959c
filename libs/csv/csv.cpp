// RFC 4180 writer and reader.
#include "csv/csv.hpp"

#include <cinttypes>
#include <cstdio>

namespace meridian::csv {

std::string field(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

void Writer::sep() {
  if (!first_) out_ << ',';
  first_ = false;
}

Writer& Writer::operator<<(std::string_view text) {
  sep();
  out_ << field(text);
  return *this;
}

Writer& Writer::operator<<(double v) {
  sep();
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  out_ << buf;
  return *this;
}

Writer& Writer::operator<<(bool v) {
  sep();
  out_ << (v ? '1' : '0');
  return *this;
}

Writer& Writer::operator<<(std::int64_t v) {
  sep();
  out_ << v;
  return *this;
}

Writer& Writer::operator<<(std::uint64_t v) {
  sep();
  out_ << v;
  return *this;
}

void Writer::end() {
  out_ << "\r\n";
  first_ = true;
}

void Writer::row(const std::vector<std::string>& fields) {
  for (const auto& f : fields) *this << f;
  end();
}

bool read_record(std::istream& in, std::vector<std::string>& fields) {
  fields.clear();
  std::string cur;
  bool quoted = false, any = false, was_quoted = false;
  for (int ch = in.get(); ch != EOF; ch = in.get()) {
    any = true;
    const char c = static_cast<char>(ch);
    if (quoted) {
      if (c == '"') {
        if (in.peek() == '"') {
          in.get();
          cur += '"';
        } else {
          quoted = false;
        }
      } else {
        cur += c;
      }
      continue;
    }
    if (c == '"' && cur.empty() && !was_quoted) {
      quoted = was_quoted = true;
    } else if (c == ',') {
      fields.push_back(cur);
      cur.clear();
      was_quoted = false;
    } else if (c == '\n') {
      fields.push_back(cur);
      return true;
    } else if (c == '\r') {
      if (in.peek() == '\n') in.get();
      fields.push_back(cur);
      return true;
    } else {
      cur += c;
    }
  }
  if (!any) return false;
  fields.push_back(cur);
  return true;
}

Table read_table(std::istream& in) {
  Table t;
  if (!read_record(in, t.header)) return t;
  for (std::size_t i = 0; i < t.header.size(); ++i) t.col[t.header[i]] = i;
  std::vector<std::string> r;
  while (read_record(in, r)) {
    if (r.size() == 1 && r[0].empty()) continue;
    t.rows.push_back(r);
  }
  return t;
}

}  // namespace meridian::csv
