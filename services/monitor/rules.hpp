// The monitor's own rules on what the hardware and the services publish: health channel limits with
// hysteresis, filter resistances, the safety chain, the hardware link, watchdog, limit switches and the
// servo's loop. Pure: samples in, observations (code, holds, severity, text) out; the AlarmBook debounces.
#pragma once
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "alarm_book.hpp"
#include "config/station.hpp"

namespace meridian::monitor {

struct Observation {
  std::string code;
  bool holds = false;
  Severity severity = Severity::kInfo;
  std::string text;
  double debounce_s = -1;  // < 0: the catalogue's
  double clear_s = -1;
};

/// A band on one channel (from the plant's nominal values, or the station file's monitor.limit).
struct Limit {
  std::string code;
  std::string channel;
  std::optional<double> min, max, ripple_max;
  double hysteresis = 0;
  double debounce_s = -1;
  double clear_s = -1;
  std::string unit;
};

/// One health channel's reading.
struct ChannelReading {
  std::string name;
  double value = 0;
  double ripple = 0;
};

class Rules {
 public:
  /// Throws std::invalid_argument naming monitor.limit[i] when a limit's code is not in the catalogue.
  explicit Rules(const meridian::config::Station& station);

  const std::vector<Limit>& limits() const { return limits_; }

  /// One health sample: every limit and filter rule, the interlocks (the health's or the encoder's flag)
  /// and breakers.
  std::vector<Observation> health(const std::vector<ChannelReading>& channels, bool interlocks_ok,
                                  bool breakers_ok, const AlarmBook& book);
  /// One encoder sample's flags: limit switches, watchdog (only while a servo is alive).
  std::vector<Observation> encoder(const bool limit_pos[2], const bool limit_neg[2], bool watchdog_tripped,
                                   bool servo_alive) const;
  /// The link rule from the encoder's arrival (station time of the newest sample, 0 when none yet).
  /// `gateway_says`: the gateway's own reason while it reports the link down ("" when none).
  Observation link(TaiNs now, TaiNs newest_encoder, bool gateway_alive, bool link_up,
                   const std::string& gateway_says = "") const;
  /// The servo's loop statistics: overruns within the window, compute p99 against its period.
  std::vector<Observation> servo_loop(TaiNs now, std::uint64_t overruns, double compute_p99_s,
                                      double period_s, const AlarmBook& book);

 private:
  std::vector<Limit> limits_;
  struct Filter {
    std::string code;
    std::string dp, q;  // channel names
    double k_nominal = 0;
    double q_min = 0;
  };
  std::vector<Filter> filters_;
  // The oil cooler: its effectiveness (oil_temp - oil_cooler_out) / (oil_temp - ambient_temp) against
  // `cooler_min_` (the station's share of the nominal), measured while the oil is `cooler_excess_c_`
  // above the air; between, the last measurement stands.
  double cooler_min_ = 0.0;
  double cooler_excess_c_ = 2.0;
  std::optional<double> cooler_last_;
  double filter_factor_ = 2.0;
  double link_timeout_s_ = 1.0;
  double overrun_window_s_ = 60;
  std::uint32_t overruns_max_ = 5;
  double budget_fraction_ = 0.5;
  std::deque<std::pair<TaiNs, std::uint64_t>> overruns_;
  std::map<std::string, double> filter_last_;  // the last resistance measured (kept while flow is low)
};

}  // namespace meridian::monitor
