#include "alarm_store.hpp"

#include <sqlite3.h>

namespace meridian::monitor {

namespace {

constexpr int kSchema = 1;

/// A prepared statement, finalized on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql, const std::string& path) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK)
      throw StoreError(path + ": " + sqlite3_errmsg(db) + " (preparing: " + sql + ")");
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind(int i, long long v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  int step() { return sqlite3_step(s_); }
  std::string text(int i) const {
    const auto* p = sqlite3_column_text(s_, i);
    return p ? reinterpret_cast<const char*>(p) : "";
  }
  long long integer(int i) const { return sqlite3_column_int64(s_, i); }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

}  // namespace

AlarmStore::AlarmStore(const std::string& path, bool read_only) : path_(path) {
  const int flags = read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError("alarm database " + path + ": " + why);
  }
  sqlite3_busy_timeout(db_, 2000);
  if (read_only) return;
  // WAL: a reader (meridianctl alarms --history) never blocks the monitor; FULL: a committed change
  // survives the process being killed right after it.
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");
  exec("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)");
  exec(
      "CREATE TABLE IF NOT EXISTS alarms (antenna TEXT NOT NULL, code TEXT NOT NULL, component TEXT, phase "
      "INTEGER, "
      "active INTEGER, severity INTEGER, highest INTEGER, text TEXT, source TEXT, changed INTEGER, raised "
      "INTEGER, "
      "cleared INTEGER, raises INTEGER, acknowledged_by TEXT, acknowledged INTEGER, muted_until INTEGER, "
      "muted_by TEXT, mute_why TEXT, action INTEGER, action_result TEXT, PRIMARY KEY (antenna, code))");
  exec(
      "CREATE TABLE IF NOT EXISTS history (id INTEGER PRIMARY KEY AUTOINCREMENT, antenna TEXT NOT NULL, "
      "code TEXT NOT NULL, tai_ns INTEGER NOT NULL, kind TEXT NOT NULL, severity INTEGER, user TEXT, text "
      "TEXT)");
  exec(
      "CREATE TABLE IF NOT EXISTS readiness (id INTEGER PRIMARY KEY AUTOINCREMENT, antenna TEXT NOT NULL, "
      "tai_ns INTEGER NOT NULL, verdict TEXT NOT NULL, report TEXT NOT NULL)");
  Stmt get(db_, "SELECT value FROM meta WHERE key = 'schema'", path_);
  if (get.step() == SQLITE_ROW) {
    const std::string v = get.text(0);
    if (v != std::to_string(kSchema))
      throw StoreError("alarm database " + path_ + ": schema " + v + ", this monitor reads schema " +
                       std::to_string(kSchema));
  } else {
    Stmt put(db_, "INSERT INTO meta (key, value) VALUES ('schema', ?1)", path_);
    put.bind(1, std::to_string(kSchema));
    if (put.step() != SQLITE_DONE) fail("writing the schema version");
  }
}

AlarmStore::~AlarmStore() { sqlite3_close(db_); }

void AlarmStore::fail(const std::string& what) const {
  throw StoreError("alarm database " + path_ + ": " + what + ": " + sqlite3_errmsg(db_));
}

void AlarmStore::exec(const char* sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string why = err ? err : "unknown error";
    sqlite3_free(err);
    throw StoreError("alarm database " + path_ + ": " + why + " (" + sql + ")");
  }
}

std::vector<Record> AlarmStore::load(const std::string& antenna) const {
  Stmt q(db_,
         "SELECT code, component, phase, active, severity, highest, text, source, changed, raised, cleared, "
         "raises, "
         "acknowledged_by, acknowledged, muted_until, muted_by, mute_why, action, action_result FROM alarms "
         "WHERE antenna = ?1 ORDER BY code",
         path_);
  q.bind(1, antenna);
  std::vector<Record> out;
  int rc;
  while ((rc = q.step()) == SQLITE_ROW) {
    Record r;
    r.code = q.text(0);
    r.component = q.text(1);
    const auto phase = q.integer(2);
    const auto sev = q.integer(4), hi = q.integer(5), act = q.integer(17);
    if (phase < 0 || phase > 3 || sev < 0 || sev > 3 || hi < 0 || hi > 3 || act < 0 || act > 2)
      throw StoreError("alarm database " + path_ + ": alarm '" + r.code +
                       "' has an out-of-range phase, severity or action");
    r.phase = static_cast<Phase>(phase);
    r.active = q.integer(3) != 0;
    r.severity = static_cast<Severity>(sev);
    r.highest = static_cast<Severity>(hi);
    r.text = q.text(6);
    r.source = q.text(7);
    r.changed = q.integer(8);
    r.raised = q.integer(9);
    r.cleared = q.integer(10);
    r.raises = static_cast<std::uint32_t>(q.integer(11));
    r.acknowledged_by = q.text(12);
    r.acknowledged = q.integer(13);
    r.muted_until = q.integer(14);
    r.muted_by = q.text(15);
    r.mute_why = q.text(16);
    r.action = static_cast<Action>(act);
    r.action_result = q.text(18);
    out.push_back(std::move(r));
  }
  if (rc != SQLITE_DONE) fail("reading the alarms");
  return out;
}

void AlarmStore::save(const std::string& antenna, const std::vector<Record>& records,
                      const std::vector<Event>& events) {
  if (records.empty() && events.empty()) return;
  exec("BEGIN IMMEDIATE");
  try {
    for (const auto& r : records) {
      Stmt s(
          db_,
          "INSERT OR REPLACE INTO alarms (antenna, code, component, phase, active, severity, highest, text, "
          "source, changed, raised, cleared, raises, acknowledged_by, acknowledged, muted_until, muted_by, "
          "mute_why, action, action_result) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, "
          "?14, "
          "?15, ?16, ?17, ?18, ?19, ?20)",
          path_);
      s.bind(1, antenna).bind(2, r.code).bind(3, r.component).bind(4, static_cast<long long>(r.phase));
      s.bind(5, static_cast<long long>(r.active)).bind(6, static_cast<long long>(r.severity));
      s.bind(7, static_cast<long long>(r.highest)).bind(8, r.text).bind(9, r.source).bind(10, r.changed);
      s.bind(11, r.raised).bind(12, r.cleared).bind(13, static_cast<long long>(r.raises));
      s.bind(14, r.acknowledged_by).bind(15, r.acknowledged).bind(16, r.muted_until).bind(17, r.muted_by);
      s.bind(18, r.mute_why).bind(19, static_cast<long long>(r.action)).bind(20, r.action_result);
      if (s.step() != SQLITE_DONE) fail("writing alarm '" + r.code + "'");
    }
    for (const auto& e : events) {
      Stmt s(db_,
             "INSERT INTO history (antenna, code, tai_ns, kind, severity, user, text) VALUES (?1, ?2, ?3, "
             "?4, ?5, "
             "?6, ?7)",
             path_);
      s.bind(1, antenna)
          .bind(2, e.code)
          .bind(3, e.t)
          .bind(4, e.kind)
          .bind(5, static_cast<long long>(e.severity));
      s.bind(6, e.user).bind(7, e.text);
      if (s.step() != SQLITE_DONE) fail("writing the history of '" + e.code + "'");
    }
    exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

void AlarmStore::save_readiness(const std::string& antenna, TaiNs t, const std::string& verdict,
                                const std::string& json) {
  Stmt s(db_, "INSERT INTO readiness (antenna, tai_ns, verdict, report) VALUES (?1, ?2, ?3, ?4)", path_);
  s.bind(1, antenna).bind(2, t).bind(3, verdict).bind(4, json);
  if (s.step() != SQLITE_DONE) fail("writing a readiness report");
}

std::vector<HistoryRow> AlarmStore::history(const std::string& antenna, std::size_t limit) const {
  Stmt q(
      db_,
      "SELECT antenna, code, tai_ns, kind, severity, user, text FROM (SELECT * FROM history WHERE ?1 = '' OR "
      "antenna = ?1 ORDER BY id DESC LIMIT ?2) ORDER BY id",
      path_);
  q.bind(1, antenna).bind(2, static_cast<long long>(limit));
  std::vector<HistoryRow> out;
  int rc;
  while ((rc = q.step()) == SQLITE_ROW) {
    HistoryRow h;
    h.antenna = q.text(0);
    h.event.code = q.text(1);
    h.event.t = q.integer(2);
    h.event.kind = q.text(3);
    const auto sev = q.integer(4);
    h.event.severity = sev >= 0 && sev <= 3 ? static_cast<Severity>(sev) : Severity::kInfo;
    h.event.user = q.text(5);
    h.event.text = q.text(6);
    out.push_back(std::move(h));
  }
  if (rc != SQLITE_DONE) fail("reading the history");
  return out;
}

std::size_t AlarmStore::history_rows() const {
  Stmt q(db_, "SELECT COUNT(*) FROM history", path_);
  if (q.step() != SQLITE_ROW) fail("counting the history");
  return static_cast<std::size_t>(q.integer(0));
}

std::string AlarmStore::meta(const std::string& key) const {
  Stmt q(db_, "SELECT value FROM meta WHERE key = ?1", path_);
  q.bind(1, key);
  return q.step() == SQLITE_ROW ? q.text(0) : std::string();
}

void AlarmStore::set_meta(const std::string& key, const std::string& value) {
  Stmt q(db_, "INSERT OR REPLACE INTO meta (key, value) VALUES (?1, ?2)", path_);
  q.bind(1, key);
  q.bind(2, value);
  if (q.step() != SQLITE_DONE) fail("writing " + key);
}

}  // namespace meridian::monitor
