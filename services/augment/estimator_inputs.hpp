// What the augment node does with its inputs before and after the estimator, as pure parts of their own:
//  - SampleMatcher keeps the newest encoder frames and pointing demands, and finds for a receiver sample
//    the encoder of its own frame (the same tick, a stamp within half a period) and the predict's geometry
//    at its instant (the newest demand at or before it, carried forward by its rate and acceleration, at
//    most two periods);
//  - EntryBlend brings the estimator's correction in over entry_s from what the servo followed before,
//    with a smoothstep weight whose rate is part of the correction's rate.
// Pure; no allocation after construction.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "estimator.hpp"

namespace meridian::augment {

/// The last N samples of a stream, newest first by at(0).
template <typename T, std::size_t N = 64>
class Ring {
 public:
  void push(const T& t) {
    v_[head_] = t;
    head_ = (head_ + 1) % N;
    n_ = n_ < N ? n_ + 1 : N;
  }
  std::size_t size() const { return n_; }
  /// i = 0 the newest; i < size().
  const T& at(std::size_t i) const { return v_[(head_ + N - 1 - i) % N]; }

 private:
  std::array<T, N> v_{};
  std::size_t n_ = 0, head_ = 0;  // head_: the next slot
};

/// One encoder frame as the estimator uses it.
struct EncoderSample {
  std::uint64_t tick = 0;
  std::int64_t tai_ns = 0;
  std::array<double, 2> angle_rad{0, 0};
};

/// One pointing demand: the predict's geometry at its stamp and whether the estimator may learn from it.
struct DemandSample {
  std::int64_t tai_ns = 0;
  bool usable = false;  // valid, tracking, not scanning, not limited
  Geometry g;
  double time_bias_s = 0;  // the time bias already in this demand
};

/// The geometry at an instant and the demand it was carried from.
struct DemandAt {
  Geometry g;
  bool usable = false;
  double time_bias_s = 0;
  double carried_s = 0;  // from the demand's stamp to the instant
};

class SampleMatcher {
 public:
  static constexpr std::size_t kKept = 64;  // 3.2 s at 20 Hz: far more than the receiver lags its frame

  explicit SampleMatcher(double period_s = 0.05);
  void add(const EncoderSample& e) { encoders_.push(e); }
  void add(const DemandSample& d) { demands_.push(d); }
  /// The encoder of a receiver sample's own frame: the same tick and a stamp within half a period of
  /// tai_ns; nullptr when it is not kept (not come yet, or a restarted gateway's new count).
  const EncoderSample* encoder_of(std::uint64_t tick, std::int64_t tai_ns) const;
  /// The predict's geometry at tai_ns: the newest demand stamped at or before it (half a period of stamp
  /// jitter allowed) carried forward along its rate and acceleration; false when none is within two
  /// periods.
  bool geometry_at(std::int64_t tai_ns, DemandAt& out) const;

 private:
  double period_s_;
  std::int64_t half_ns_;
  Ring<EncoderSample, kKept> encoders_;
  Ring<DemandSample, kKept> demands_;
};

/// The correction sent and its rate.
struct Blended {
  std::array<double, 2> correction_rad{0, 0};
  std::array<double, 2> rate_rad_s{0, 0};
};

class EntryBlend {
 public:
  explicit EntryBlend(double entry_s = 1.0, double limit_rad = 0.01) : entry_s_(entry_s), limit_(limit_rad) {}
  /// From now (tai_ns), blend from what was sent last towards the model.
  void start(std::int64_t tai_ns) {
    from_tai_ = tai_ns;
    from_ = sent_;
  }
  /// The correction at tai_ns for the model's correction `model` and its rate `model_rate`: weight w(u),
  /// u = (t - start) / entry_s, smoothstep; w (model) + (1 - w) (from), held within the limit, and its
  /// rate w (model rate) + w' (model - from). Not augmenting: nothing is sent, and nothing is blended from.
  Blended step(std::int64_t tai_ns, const std::array<double, 2>& model,
               const std::array<double, 2>& model_rate, bool augmenting);
  /// What was sent last (zero when not augmenting).
  const std::array<double, 2>& sent() const { return sent_; }

 private:
  double entry_s_, limit_;
  std::int64_t from_tai_ = 0;
  std::array<double, 2> from_{0, 0}, sent_{0, 0};
};

}  // namespace meridian::augment
