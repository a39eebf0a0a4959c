// The service skeleton.
#include "node/node.hpp"
#include "node/main.hpp"

#include "node/cli.hpp"
#include "node/freeze_watch.hpp"

#include "security/security.hpp"

#include "config/deployment.hpp"

#include <algorithm>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>

#include <mutex>
#include <tuple>
#include <utility>

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <fstream>

#include "config/text_proto.hpp"

namespace meridian::node {

namespace msg = meridian::msg;

namespace {
/// Loop samples kept for the percentiles: 83 minutes at 20 Hz, 8 at 200 Hz.
constexpr std::size_t kLoopWindow = 100000;

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}
}  // namespace

ServiceStateWriter::ServiceStateWriter(meridian::dds::Participant& participant, const std::string& antenna,
                                       const std::string& service, const meridian::time::Clock& clock,
                                       const std::string& host)
    : participant_(participant),
      writer_(participant.writer<meridian::dds::topic::ServiceState>()),
      clock_(&clock) {
  last_.antenna(antenna);
  last_.service(service);
  last_.host(host.empty() ? host_name() : host);
  last_.pid(static_cast<std::int32_t>(getpid()));
  last_.started_tai_ns(meridian::time::RealClock().now());
  beat_ = std::thread([this] { beat(); });
}

void ServiceStateWriter::beat() {
  std::unique_lock lock(mutex_);
  while (!beat_stop_) {
    beat_cv_.wait_for(lock, kHeartbeat, [this] { return beat_stop_; });
    if (beat_stop_ || !written_) continue;
    last_.heartbeat(last_.heartbeat() + 1);
    last_.host_tai_ns(meridian::time::RealClock().now());
    writer_.write(last_);
  }
}

ServiceStateWriter::~ServiceStateWriter() {
  {
    std::lock_guard lock(mutex_);
    beat_stop_ = true;
  }
  beat_cv_.notify_all();
  beat_.join();
}

void ServiceStateWriter::refresh_inputs() {
  if (!written_) return;
  auto inputs = participant_.matched_inputs();
  if (inputs.size() > 32) inputs.resize(32);
  // Written again when its inputs changed, and (lockstep) once the process has heard station time: a
  // process restarted while time is held counts as back only then (the scenario runner).
  if (inputs == last_.inputs() && (last_.tai_ns() != 0 || clock_->now() == 0)) return;
  set(last_.state(), last_.reason(), true);  // takes the inputs and the time again
}

void ServiceStateWriter::set(msg::ServiceStateKind state, const std::string& reason, bool force) {
  if (written_ && !force && last_.state() == state && last_.reason() == reason) return;
  auto inputs = participant_.matched_inputs();
  if (inputs.size() > 32) inputs.resize(32);
  std::lock_guard lock(mutex_);
  last_.inputs(inputs);
  last_.state(state);
  last_.reason(reason);
  last_.tai_ns(clock_->now());
  last_.seq(last_.seq() + 1);
  last_.host_tai_ns(meridian::time::RealClock().now());
  writer_.write(last_);
  written_ = true;
}

LoopStats::LoopStats(meridian::dds::Participant& participant, const std::string& antenna,
                     const std::string& service, const LoopClock& clock, bool lockstep)
    : participant_(participant),
      writer_(participant.writer<meridian::dds::topic::LoopStats>()),
      clock_(clock),
      compute_(kLoopWindow),
      jitter_(kLoopWindow),
      scratch_(kLoopWindow),
      lockstep_(lockstep) {
  sample_.antenna(antenna);
  sample_.service(service);
  sample_.lockstep(lockstep);
  sample_.period_s(clock.period_s());
}

void LoopStats::end() {
  if (started_.time_since_epoch().count() != 0)
    compute_.add(std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count());
  started_ = {};
  ++iterations_;
  if (!lockstep_ && clock_.last_interval_s() > 0.0) jitter_.add(clock_.last_jitter_s());
}

void LoopStats::maybe_publish(bool force) {
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - published_ < std::chrono::seconds(1)) return;
  published_ = now;
  // Percentiles by selection in the kept scratch: about once a second, outside the tick's own work.
  const auto c = compute_.summary(scratch_);
  const auto j = jitter_.summary(scratch_);
  sample_.tai_ns(clock_.now());
  sample_.seq(sample_.seq() + 1);
  sample_.iterations(iterations_);
  sample_.compute_p50_s(c.p50);
  sample_.compute_p99_s(c.p99);
  sample_.compute_max_s(c.max);
  sample_.jitter_p99_s(j.p99);
  sample_.jitter_max_s(j.max);
  sample_.overruns(clock_.overruns());
  sample_.late_inputs(late_inputs_);
  sample_.lockstep_expired(clock_.counters().expired);
  sample_.peer_lost(clock_.counters().peer_lost);
  sample_.write_failures(participant_.write_failures());
  writer_.write(sample_);
}

std::string LoopStats::json() const {
  return "{\"iterations\":" + std::to_string(iterations_) +
         ",\"lockstep\":" + (lockstep_ ? "true" : "false") +
         ",\"compute\":" + meridian::time::DurationSamples::json(compute_.summary(scratch_)) +
         ",\"jitter\":" + meridian::time::DurationSamples::json(jitter_.summary(scratch_)) +
         ",\"overruns\":" + std::to_string(clock_.overruns()) +
         ",\"late_inputs\":" + std::to_string(late_inputs_) +
         ",\"lockstep_expired\":" + std::to_string(clock_.counters().expired) +
         ",\"peer_lost\":" + std::to_string(clock_.counters().peer_lost) +
         ",\"newer_tick\":" + std::to_string(clock_.counters().newer_tick) +
         ",\"write_failures\":" + std::to_string(participant_.write_failures()) +
         [&] {
           std::string e;
           for (const auto& [k, v] : extras_) e += ",\"" + k + "\":" + v;
           return e;
         }() +
         "}";
}

std::unique_ptr<meridian::dds::Participant> open_participant(
    const meridian::config::StationFile& station, std::uint32_t domain, const std::string& name,
    const std::string& host, bool server, std::string* host_out, const std::string& identity,
    eprosima::fastdds::dds::DomainParticipantListener* listener, const std::string& antenna) {
  namespace mc = meridian::config;
  const auto& st = station.station;
  meridian::dds::Participant::Properties props;
  if (!station.security_dir.empty()) {
    // The credentials are checked here first, so that a bad one is refused with its reason (Fast DDS would
    // refuse it with a line of its own log, or start a participant that matches no one).
    // A process of one antenna of a station of several (the file is the antenna's view) authenticates as
    // that antenna's, whose grant holds only its partition; `identity`, when given, is a person's or a
    // tool's, station-wide.
    const std::string id =
        identity.empty() ? meridian::security::identity_of_name(name, station.antenna) : identity;
    try {
      meridian::security::check_identity(station.security_dir, id);
    } catch (const meridian::security::SecurityError& e) {
      throw std::runtime_error(station.path + ": security.dir: " + e.what());
    }
    props = meridian::security::participant_properties(station.security_dir, id);
    if (identity.empty() &&
        meridian::security::serves_one_antenna(meridian::security::identity_of_name(name)))
      spdlog::info("DDS Security: {} authenticates as '{}'", name, id);
  }
  std::string used;
  if (!host.empty() || server || mc::needs_host_profile(st))
    used = mc::pick_host(st, host, mc::local_ipv4_addresses(), mc::local_hostname()).name();
  if (host_out) *host_out = used;
  if (!mc::needs_host_profile(st) && !server)
    return std::make_unique<meridian::dds::Participant>(station.profiles_path, domain, name, "", "", props,
                                                        listener, antenna);
  std::optional<int> index;
  if (server) {
    index = mc::discovery_server_on(st, used);
    if (!index)
      throw std::runtime_error("host '" + used +
                               "' runs no discovery server of the station file (dds.discovery.server)");
  }
  const auto profile = mc::host_participant_profile(st, used, domain, index);
  return std::make_unique<meridian::dds::Participant>(station.profiles_path, domain, name, profile.name,
                                                      profile.xml, props, listener, antenna);
}

std::string per_host_name(const std::string& base, int argc, char** argv) {
  std::string station, host;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--station") station = argv[i + 1];
    if (std::string(argv[i]) == "--host") host = argv[i + 1];
  }
  try {
    namespace mc = meridian::config;
    const auto file = mc::load_station(station);
    return base + "@" +
           mc::pick_host(file.station, host, mc::local_ipv4_addresses(), mc::local_hostname()).name();
  } catch (const std::exception&) {
    return base;
  }
}

Node::Node(const Options& options) : options_(options) {
  station_ = meridian::config::load_station(options.station_path, options.antenna);
  antenna_ = station_.station.name();
  // A station of several antennas: a process of one antenna names it; a station-wide one keys its own
  // samples by the station's name and reads and writes every antenna's partition.
  const bool several = station_.station.antenna_size() > 0;
  if (several && !options.station_wide)
    throw std::runtime_error(station_.path + ": this station has the antennas " +
                             meridian::config::quoted_antenna_names(station_.station) +
                             ": --antenna NAME says which one " + options.binary + " serves");
  const std::uint32_t domain =
      options.domain >= 0 ? static_cast<std::uint32_t>(options.domain) : station_.station.dds().domain();
  participant_ = open_participant(station_, domain, options.binary, options.host, options.discovery_server,
                                  &host_, "", nullptr, several ? std::string() : antenna_);
  const double period = 1.0 / rate_hz();
  waiter_ = std::make_unique<Waiter>();
  prepare(*waiter_);
  if (options.lockstep) {
    clock_reader_.emplace(participant_->reader<meridian::dds::topic::Clock>());
    waiter_->add(*clock_reader_);
    clock_ = std::make_unique<LoopClock>(period, antenna_, &*clock_reader_,
                                         station_.station.servo().lockstep_guard_s());
  } else {
    clock_ = std::make_unique<LoopClock>(period);
  }
  state_ = std::make_unique<ServiceStateWriter>(*participant_, antenna_, options.binary, *clock_, host_);
  stats_ = std::make_unique<LoopStats>(*participant_, antenna_, options.binary, *clock_,
                                       options.lockstep || options.time_master);
}

Node::~Node() = default;

class SingleInstance::Gone : public eprosima::fastdds::dds::DataReaderListener {
 public:
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& st) override {
    if (st.current_count_change < 0) add(st.last_publication_handle);
  }
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& st) override {
    if (st.not_alive_count_change > 0) add(st.last_publication_handle);
  }
  std::vector<eprosima::fastdds::dds::InstanceHandle_t> take() {
    std::lock_guard lock(mutex_);
    return std::exchange(gone_, {});
  }

 private:
  void add(const eprosima::fastdds::dds::InstanceHandle_t& h) {
    std::lock_guard lock(mutex_);
    gone_.push_back(h);
  }
  std::mutex mutex_;
  std::vector<eprosima::fastdds::dds::InstanceHandle_t> gone_;
};

SingleInstance::SingleInstance(meridian::dds::Participant& participant, const ServiceStateWriter& self)
    : reader_(participant.reader<meridian::dds::topic::ServiceState>()),
      self_(self),
      gone_(std::make_unique<Gone>()) {
  using eprosima::fastdds::dds::StatusMask;
  reader_.raw()->set_listener(gone_.get(), StatusMask::subscription_matched()
                                               << StatusMask::liveliness_changed());
}

SingleInstance::~SingleInstance() {
  if (reader_.raw()) reader_.raw()->set_listener(nullptr);
}

std::string SingleInstance::describe(const meridian::msg::ServiceState& s) {
  return s.service() + " pid " + std::to_string(s.pid()) + " on " + s.host();
}

SingleInstance::Verdict SingleInstance::settle(std::chrono::milliseconds limit) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto n = reader_.matched();
  auto since = start;
  Verdict v = check();
  while (clock::now() < start + limit && !stop_requested()) {
    if (clock::now() >= start + std::chrono::milliseconds(500) &&
        clock::now() - since >= std::chrono::milliseconds(400) && heard_.size() >= n)
      break;
    reader_.wait(std::chrono::milliseconds(20));
    v = check();
    if (reader_.matched() != n) {
      n = reader_.matched();
      since = clock::now();
    }
  }
  return v;
}

SingleInstance::Verdict SingleInstance::check() {
  for (const auto& h : gone_->take()) {
    rivals_.erase(
        std::remove_if(rivals_.begin(), rivals_.end(), [&](const Rival& r) { return r.writer == h; }),
        rivals_.end());
    heard_.erase(std::remove(heard_.begin(), heard_.end(), h), heard_.end());
  }
  meridian::msg::ServiceState s;
  eprosima::fastdds::dds::InstanceHandle_t writer;
  const auto& me = self_.sample();
  while (reader_.take(s, writer)) {
    if (std::find(heard_.begin(), heard_.end(), writer) == heard_.end()) heard_.push_back(writer);
    if (s.antenna() != me.antenna() || s.service() != me.service()) continue;
    if (s.host() == me.host() && s.pid() == me.pid()) continue;  // this process
    const std::string who = describe(s);
    auto it = std::find_if(rivals_.begin(), rivals_.end(), [&](const Rival& r) { return r.who == who; });
    if (s.state() == meridian::msg::SERVICE_STOPPED) {
      if (it != rivals_.end()) rivals_.erase(it);
      continue;
    }
    // The earlier start keeps the antenna; a tie goes to the smaller host and pid.
    const bool earlier = s.started_tai_ns() < me.started_tai_ns() ||
                         (s.started_tai_ns() == me.started_tai_ns() &&
                          std::make_pair(s.host(), s.pid()) < std::make_pair(me.host(), me.pid()));
    if (it == rivals_.end()) {
      rivals_.push_back({who, earlier, writer});
    } else {
      it->earlier = earlier;
      it->writer = writer;
    }
  }
  Verdict v;
  for (const auto& r : rivals_) {
    if (r.earlier)
      v.yield_to = r.who;
    else
      v.refused.push_back(r.who);
  }
  return v;
}

AlarmWriter::AlarmWriter(meridian::dds::Participant& participant, std::string antenna, std::string source)
    : writer_(participant.writer<meridian::dds::topic::Alarm>()),
      antenna_(std::move(antenna)),
      source_(std::move(source)) {}

void AlarmWriter::set(const std::string& code, bool active, meridian::msg::Severity severity,
                      const std::string& text, meridian::time::TaiNs now, meridian::time::TaiNs from,
                      meridian::time::TaiNs to) {
  meridian::msg::Alarm a;
  a.antenna(antenna_);
  a.code(code);
  a.tai_ns(now);
  a.seq(++seq_);
  a.source(source_);
  a.severity(severity);
  a.active(active);
  a.text(text);
  a.from_tai_ns(from);
  a.to_tai_ns(to);
  writer_.write(a);
  const auto it =
      std::find_if(active_.begin(), active_.end(), [&](const Raised& r) { return r.code == code; });
  if (active && it == active_.end()) active_.push_back({code, now, severity});
  if (!active && it != active_.end()) active_.erase(it);
}

void AlarmWriter::clear(const std::string& code, const std::string& text, meridian::time::TaiNs now) {
  const auto it =
      std::find_if(active_.begin(), active_.end(), [&](const Raised& r) { return r.code == code; });
  if (it == active_.end()) return;
  const Raised r = *it;
  set(code, false, r.severity, text, now, r.at, now);
}

bool AlarmWriter::active(const std::string& code) const {
  return std::find_if(active_.begin(), active_.end(), [&](const Raised& r) { return r.code == code; }) !=
         active_.end();
}

double Node::rate_hz() const {
  return options_.rate_hz > 0 ? options_.rate_hz : station_.station.servo().rate_hz();
}

void Node::finish() {
  stats_->maybe_publish(true);
  const std::string j = stats_->json();
  spdlog::info("{} loop statistics: {}", options_.binary, j);
  if (!options_.stats_path.empty()) {
    std::ofstream out(options_.stats_path);
    out << j << "\n";
    if (!out) spdlog::error("cannot write loop statistics to {}", options_.stats_path);
  }
}

Main::Main(std::string binary, std::string description, Features features)
    : app_(binary + ": " + description), features_(features) {
  options_.binary = std::move(binary);
  app_.add_option("--station", options_.station_path, "station file (deploy/stations/*.pbtxt)")->required();
  app_.add_option("--domain", options_.domain, "DDS domain (default: the station file's)")
      ->check(CLI::Range(0, static_cast<int>(meridian::dds::kMaxDomain)));
  app_.add_option("--log-level", options_.log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  app_.add_option("--stats", options_.stats_path, "write loop statistics (JSON) to this file at exit");
  app_.add_option(
      "--host", options_.host,
      "this machine's host in the station file (default: by address or name, where it has hosts)");
  options_.discovery_server = features_.discovery_server;
  options_.station_wide = features_.station_wide;
  if (!features_.station_wide)
    app_.add_option("--antenna", options_.antenna,
                    "the antenna this process serves, in a station of several (antenna { name ... })");
  if (features_.clock)
    app_.add_option("--clock", clock_, "sim (lockstep on meridian/clock) or real")
        ->check(CLI::IsMember({"sim", "real"}));
  if (features_.rate)
    app_.add_option("--rate-hz", options_.rate_hz, "loop rate (default: the station's servo rate)")
        ->check(CLI::Range(1.0, 2000.0));
  if (features_.realtime) {
    app_.add_option("--realtime", realtime_.priority,
                    "run every thread SCHED_FIFO at this priority (1-98; default 0: normal scheduling)")
        ->check(CLI::Range(0, kMaxRealtimePriority));
    app_.add_flag("--lock-memory", realtime_.lock_memory,
                  "lock the process's memory (mlockall) against paging");
    app_.add_option("--cpus", cpus_, "run only on these CPUs, e.g. 1 or 0-1 (default: every CPU)")
        ->check([](const std::string& v) {
          try {
            parse_cpu_list(v);
            return std::string();
          } catch (const std::invalid_argument& e) {
            return std::string(e.what());
          }
        });
  }
}

int Main::run(int argc, char** argv, const std::function<int(Node&)>& body) {
  if (const int rc = parse_command_line(app_, argc, argv); rc >= 0) return rc;
  spdlog::set_level(spdlog::level::from_str(options_.log_level));
  // Before any thread exists (the stop handler's, Fast DDS's): they inherit the policy and the CPU set.
  if (!cpus_.empty()) realtime_.cpus = parse_cpu_list(cpus_);
  options_.realtime = apply_realtime(realtime_);
  for (const auto& r : options_.realtime.refused)
    spdlog::warn("{}: refused by this machine, running without it: {}", options_.binary, r);
  install_stop();
  options_.lockstep = features_.clock && clock_ == "sim";
  options_.time_master = time_master_ && time_master_();
  try {
    Node node(options_);
    spdlog::info("{}: {} domain {} {}, {}", options_.binary, node.antenna(), node.domain(),
                 node.clock().lockstep() ? "lockstep" : "real time", options_.realtime.summary());
    if (features_.realtime) node.stats().set_extra("realtime", options_.realtime.json());
    std::unique_ptr<FreezeWatch> freeze;
    if (features_.restart_after_freeze) {
      const auto& d = node.participant().raw()->get_qos().wire_protocol().builtin.discovery_config;
      const auto secs = [](const eprosima::fastrtps::Duration_t& t) { return t.seconds + t.nanosec * 1e-9; };
      const double lease = secs(d.leaseDuration), announce = secs(d.leaseDuration_announcementperiod);
      if (lease > announce && lease < 3600.0)
        freeze = std::make_unique<FreezeWatch>(options_.binary, lease - announce, supervised());
    }
    const int rc = body(node);
    node.state().set(msg::SERVICE_STOPPED,
                     freeze && freeze->tripped() ? "stopped to start afresh" : "stopped");
    node.finish();
    return freeze && freeze->tripped() ? kExitRestart : rc;
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", options_.binary, e.what());
    return 1;
  }
}

}  // namespace meridian::node
