// The monitor's database (SQLite): the present record of every alarm, the history of what happened to
// each, and the readiness reports. Every change is written in one transaction before it is published, so
// a monitor killed at any point restarts with every active alarm, acknowledgement, mute and history row.
#pragma once
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "alarm_book.hpp"

struct sqlite3;

namespace meridian::monitor {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct HistoryRow {
  std::string antenna;
  Event event;
};

class AlarmStore {
 public:
  /// Opens (creating when absent) the database; read_only for tools. Throws StoreError naming the path.
  explicit AlarmStore(const std::string& path, bool read_only = false);
  ~AlarmStore();
  AlarmStore(const AlarmStore&) = delete;
  AlarmStore& operator=(const AlarmStore&) = delete;

  std::vector<Record> load(const std::string& antenna) const;
  /// The records and the events, in one transaction.
  void save(const std::string& antenna, const std::vector<Record>& records, const std::vector<Event>& events);
  void save_readiness(const std::string& antenna, TaiNs t, const std::string& verdict,
                      const std::string& json);
  /// The newest `limit` history rows of the antenna ("" for all), oldest first.
  std::vector<HistoryRow> history(const std::string& antenna, std::size_t limit) const;
  std::size_t history_rows() const;
  /// A value of the meta table ("" when absent), and its writing (the monitor's running marker).
  std::string meta(const std::string& key) const;
  void set_meta(const std::string& key, const std::string& value);
  const std::string& path() const { return path_; }

 private:
  void exec(const char* sql) const;
  [[noreturn]] void fail(const std::string& what) const;
  std::string path_;
  sqlite3* db_ = nullptr;
};

}  // namespace meridian::monitor
