// Augment node: per track error, the report's G_f per axis (integrating only while the servo is in AUGMENT
// and the error is valid) and the predict-error estimator (updated whenever the error, the encoder of the
// same frame and the predict are all valid); the correction sent is the one augment.method selects.
#include "augment_node.hpp"

#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <cmath>

#include "augment_core.hpp"
#include "estimator.hpp"
#include "estimator_inputs.hpp"

namespace meridian::augment {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::node::Await;

namespace {

/// The estimator's parameters from the station file: its measurement noise is the receiver's.
EstimatorParams estimator_params(const meridian::config::Station& s, double period_s) {
  const auto& e = s.augment().estimator();
  EstimatorParams p;
  p.noise_rms_rad = s.receiver().noise_rms_mrad() * 1e-3;
  p.noise_bandwidth_rad_s = s.receiver().noise_bandwidth_rad_s();
  p.period_s = period_s;
  p.time_bias_prior_s = e.time_bias_prior_ms() * 1e-3;
  p.misalignment_prior_rad = e.misalignment_prior_mrad() * 1e-3;
  p.time_bias_walk_s2_s = e.time_bias_walk_ms2_s() * 1e-6;
  p.residual_walk_rad2_s = e.residual_walk_mrad2_s() * 1e-6;
  p.gate_sigma = e.gate_sigma();
  p.refit_after = std::max(1, static_cast<int>(std::lround(e.refit_after_s() / period_s)));
  return p;
}

}  // namespace

struct AugmentNode::Impl {
  meridian::node::Node& node;
  std::string antenna;
  bool use_estimator = false;
  double period = 0.05, limit = 0.01;
  std::array<AugmentFilter, 2> filter;
  PredictErrorEstimator est;
  meridian::dds::Reader<msg::TrackError> errors;
  meridian::dds::Reader<msg::ServoStatus> status;
  meridian::dds::Reader<msg::Encoder> encoder;
  meridian::dds::Reader<msg::AxisCommand> command;
  meridian::dds::Writer<msg::Correction> writer;
  meridian::dds::Writer<msg::PredictErrorEstimate> estimate_writer;
  meridian::node::Waiter waiter;  // track errors drive this loop, not clock ticks
  msg::Correction c;
  msg::PredictErrorEstimate pe;
  bool augmenting = false, was_augmenting = false;
  bool have_status = false;
  std::uint64_t status_tick = 0;
  meridian::time::TaiNs status_tai = 0;
  SampleMatcher matcher;
  EntryBlend blend;
  std::uint64_t encoder_tick = 0, command_tick = 0;
  bool have_encoder = false, have_command = false;
  std::string target, pending_target;
  bool retarget = false;
  // The estimator's time and what it publishes.
  meridian::time::TaiNs est_tai = 0, since_tai = 0, last_published = 0;
  std::array<double, 2> innov_ms{0, 0};  // exponential mean of the squared innovation, 10 s
  bool updating = false, published_updating = false;
  std::uint64_t no_geometry = 0, refused_inputs = 0;
  double demand_time_bias = 0;  // the time bias of the demands the estimate is of

  explicit Impl(meridian::node::Node& n, const std::string& method)
      : node(n),
        antenna(n.antenna()),
        errors(n.participant().reader<topic::TrackError>()),
        status(n.participant().reader<topic::ServoStatus>()),
        encoder(n.participant().reader<topic::Encoder>()),
        command(n.participant().reader<topic::PointingCommand>()),
        writer(n.participant().writer<topic::Correction>()),
        estimate_writer(n.participant().writer<topic::AugmentEstimate>()) {
    const auto& s = n.station();
    period = 1.0 / n.rate_hz();
    const double kf = s.augment().crossover_rad_s() / 10.0;
    limit = s.augment().correction_limit_deg() * meridian::config::kDegToRad;
    matcher = SampleMatcher(period);
    blend = EntryBlend(s.augment().estimator().entry_s(), limit);
    filter = {AugmentFilter(kf, period, limit), AugmentFilter(kf, period, limit)};
    est = PredictErrorEstimator(estimator_params(s, period));
    use_estimator =
        method.empty() ? s.augment().method() == meridian::config::ESTIMATOR : method == "estimator";
    spdlog::info(
        "meridian-augment: {} in AUGMENT; K_f {:.4f} rad/s at {:.1f} Hz; estimator noise {:.3f} mrad over "
        "{:.1f} "
        "rad/s ({:.3f} mrad per sample)",
        use_estimator ? "the estimator's correction" : "the report's filter G_f", kf, 1.0 / period,
        s.receiver().noise_rms_mrad(), s.receiver().noise_bandwidth_rad_s(),
        std::sqrt(est.sample_variance()) * 1e3);
    n.prepare(waiter);
    waiter.add(errors).add(status).add(encoder).add(command);
    c.antenna(antenna);
    pe.antenna(antenna);
  }

  void take_status() {
    msg::ServoStatus st;
    while (status.take(st)) {
      if (st.antenna() != antenna || (have_status && st.tai_ns() < status_tai)) continue;
      augmenting = st.mode() == msg::MODE_AUGMENT;
      status_tick = st.tick();
      status_tai = st.tai_ns();
      have_status = true;
    }
  }

  /// A sample the estimator cannot use, logged (the first, then every hundredth) and counted in the stats.
  void refuse_input(const char* why) {
    if (refused_inputs++ % 100 == 0)
      spdlog::warn("estimator: {}: sample refused ({} so far)", why, refused_inputs);
  }

  void take_inputs() {
    take_status();
    msg::Encoder e;
    while (encoder.take(e)) {
      // Kept as they come: a lookup matches the receiver sample's own frame, so a repeat, a restarted
      // gateway's new count or a peer's stray stamp matches nothing it should not.
      if (e.antenna() != antenna) continue;
      if (!std::isfinite(e.axis()[0].angle_rad()) || !std::isfinite(e.axis()[1].angle_rad())) {
        refuse_input("encoder angle not finite");  // never a measurement: no sample of this frame
        encoder_tick = e.tick();                   // but it has come: a lockstep wait for it is over
        have_encoder = true;
        continue;
      }
      matcher.add(EncoderSample{e.tick(), e.tai_ns(), {e.axis()[0].angle_rad(), e.axis()[1].angle_rad()}});
      encoder_tick = e.tick();
      have_encoder = true;
    }
    msg::AxisCommand m;
    while (command.take(m)) {
      if (m.antenna() != antenna) continue;
      bool finite = std::isfinite(m.time_bias_s());
      for (const auto& a : m.axis())
        finite = finite && std::isfinite(a.position_rad()) && std::isfinite(a.velocity_rad_s()) &&
                 std::isfinite(a.accel_rad_s2());
      if (!finite) {
        refuse_input("pointing demand not finite");  // no geometry from it: the model is held
        command_tick = m.tick();
        have_command = true;
        continue;
      }
      DemandSample d;
      d.tai_ns = m.tai_ns();
      d.usable = m.valid() && m.tracking() && !m.scanning() && !m.limited() &&
                 std::isfinite(m.position_bias_rad()[0]) && std::isfinite(m.position_bias_rad()[1]);
      d.time_bias_s = m.time_bias_s();
      for (std::size_t i = 0; i < 2; ++i) {
        d.g.position_rad[i] = m.axis()[i].position_rad();
        d.g.velocity_rad_s[i] = m.axis()[i].velocity_rad_s();
        d.g.accel_rad_s2[i] = m.axis()[i].accel_rad_s2();
      }
      matcher.add(d);
      command_tick = m.tick();
      have_command = true;
      if (m.valid() && m.target() != target && m.target() != pending_target) {
        pending_target = m.target();
        retarget = true;
      }
    }
  }

  /// One estimator step on this track error; returns the geometry of its instant (false: none).
  bool estimate(const msg::TrackError& e, Geometry& g) {
    const meridian::time::TaiNs t = e.tai_ns();
    if (retarget) {
      retarget = false;
      target = pending_target;
      est.reset();
      since_tai = t;
      innov_ms = {0, 0};
      if (augmenting) blend.start(t);  // from what the servo follows now, not from zero
      spdlog::info("estimator: target '{}': estimated afresh", target);
    }
    if (est_tai != 0 && t > est_tai) est.predict(static_cast<double>(t - est_tai) * 1e-9);
    if (t > est_tai) est_tai = t;
    DemandAt at;
    const bool have_g = matcher.geometry_at(t, at);
    if (have_g)
      g = at.g;
    else
      ++no_geometry;
    // The estimate is of the error of the demand, biases included (as the report's filter sees it). A new
    // time bias in the demand (the estimate handed to the pointing service, or the operator's) moves the
    // error it leaves by as much: the model follows at once instead of learning it again.
    if (have_g && at.time_bias_s != demand_time_bias) {
      // Finite: a demand whose time bias is not is refused before it is matched.
      est.shift_time_bias(-(at.time_bias_s - demand_time_bias));
      spdlog::info("estimator: the demand's time bias {:+.3f} -> {:+.3f} ms; the estimate moved with it",
                   demand_time_bias * 1e3, at.time_bias_s * 1e3);
      demand_time_bias = at.time_bias_s;
    }
    updating = false;
    const EncoderSample* enc = matcher.encoder_of(e.tick(), t);
    if (have_g && at.usable && e.valid() && enc) {
      const std::uint64_t refits = est.refits();
      const std::array<double, 2> z{enc->angle_rad[0] + e.error_rad()[0] - g.position_rad[0],
                                    enc->angle_rad[1] + e.error_rad()[1] - g.position_rad[1]};
      updating = est.update(z, g) > 0;
      if (est.refits() != refits) {
        spdlog::warn("estimator: {} samples in a row off the model by more than {:g} sigma: estimated afresh",
                     node.station().augment().estimator().refit_after_s() / period,
                     node.station().augment().estimator().gate_sigma());
        since_tai = t;
        if (augmenting) blend.start(t);
      }
      const double w = period / 10.0;
      for (std::size_t i = 0; i < 2; ++i)
        if (est.innovation_taken()[i])
          innov_ms[i] += w * (est.innovation_rad()[i] * est.innovation_rad()[i] - innov_ms[i]);
    }
    return have_g;
  }

  void publish_estimate(meridian::time::TaiNs t, const Geometry& g, bool have_g) {
    pe.tai_ns(t);
    pe.seq(pe.seq() + 1);
    pe.target(target);
    pe.in_use(use_estimator);
    pe.updating(updating);
    pe.time_bias_s(est.time_bias_s());
    pe.time_bias_sigma_s(est.time_bias_sigma_s());
    pe.misalignment_rad(est.misalignment_rad());
    pe.misalignment_sigma_rad(est.misalignment_sigma_rad());
    pe.residual_rad(est.residual_rad());
    pe.residual_sigma_rad(est.residual_sigma_rad());
    pe.correction_sigma_rad(have_g ? est.correction_sigma(g) : std::array<double, 2>{NAN, NAN});
    pe.innovation_rms_rad({std::sqrt(innov_ms[0]), std::sqrt(innov_ms[1])});
    pe.samples(est.samples());
    pe.refused(est.refused());
    pe.refits(est.refits());
    pe.since_tai_ns(since_tai);
    estimate_writer.write(pe);
    last_published = t;
    published_updating = updating;
  }

  void handle(const msg::TrackError& e) {
    const bool integrate = augmenting && e.valid();
    std::array<double, 2> gf{}, gf_rate{};
    for (std::size_t i = 0; i < 2; ++i) {
      gf[i] = filter[i].step(e.error_rad()[i], integrate);
      gf_rate[i] = integrate ? filter[i].rate() : 0.0;
    }
    Geometry g;
    const bool have_g = estimate(e, g);
    if (augmenting && !was_augmenting) blend.start(e.tai_ns());
    was_augmenting = augmenting;
    if (use_estimator) {
      // The model's correction at this instant, blended in over entry_s from what the servo followed before
      // (nothing on entry from another mode; the previous output after a fresh estimate).
      // Without the demand's geometry (no pointing command near this sample) the model cannot be evaluated:
      // the last correction is held.
      std::array<double, 2> cm = blend.sent(), cr{0, 0};
      if (have_g) {
        cm = est.correction(g);
        cr = est.correction_rate(g);
      }
      const Blended b = blend.step(e.tai_ns(), cm, cr, augmenting);
      c.correction_rad() = b.correction_rad;
      c.rate_rad_s() = b.rate_rad_s;
      c.frozen(!(augmenting && updating && have_g));
    } else {
      for (std::size_t i = 0; i < 2; ++i) {
        c.correction_rad()[i] = gf[i];
        c.rate_rad_s()[i] = gf_rate[i];
      }
      c.frozen(!integrate);
    }
    c.tai_ns(e.tai_ns());
    c.seq(c.seq() + 1);
    c.tick(e.tick());
    c.valid(std::isfinite(c.correction_rad()[0]) && std::isfinite(c.correction_rad()[1]) &&
            std::isfinite(c.rate_rad_s()[0]) && std::isfinite(c.rate_rad_s()[1]));
    writer.write(c);
    if (e.tai_ns() - last_published >= 1'000'000'000 || updating != published_updating ||
        pe.target() != target)
      publish_estimate(e.tai_ns(), g, have_g);
    const bool active = use_estimator ? augmenting : integrate;
    node.state().set(
        active ? msg::SERVICE_ENABLED : msg::SERVICE_STANDBY,
        use_estimator
            ? (augmenting ? (updating ? "estimator: correcting, estimating"
                                      : "estimator: correcting on the model, no valid track error")
                          : "estimator: servo not in AUGMENT")
            : (integrate ? "integrating"
                         : (augmenting ? "frozen: track error invalid" : "frozen: servo not in AUGMENT")));
  }

  /// In lockstep, waits for `ready` while its writer lives (a stream the run does not have is not waited
  /// for).
  template <typename R>
  void await_input(meridian::node::LoopClock& clock, R& reader, const std::function<bool()>& ready) {
    if (reader.matched() == 0) return;
    const auto out = clock.await(
        waiter, [&] { take_inputs(); }, ready, [&] { return reader.alive_writers() > 0; },
        std::chrono::steady_clock::time_point::max());
    if (out != Await::kReady) node.stats().late_input();
  }

  int run() {
    node.state().set(msg::SERVICE_STANDBY,
                     use_estimator ? "estimator: servo not in AUGMENT" : "frozen: servo not in AUGMENT");
    auto& clock = node.clock();
    node.run_on_samples(
        waiter, errors, [&] { take_inputs(); },
        [&](const msg::TrackError& e) {
          // In lockstep, so that every run takes the same samples on the same ticks: the servo's mode as of
          // the tick before (its status of tick k-1), the encoder of this frame and the predict of this tick,
          // each waited for as long as its writer lives.
          if (clock.lockstep() && e.tick() > 0) {
            await_input(clock, status, [&] { return have_status && status_tick + 1 >= e.tick(); });
            await_input(clock, encoder, [&] { return have_encoder && encoder_tick >= e.tick(); });
            await_input(clock, command, [&] { return have_command && command_tick >= e.tick(); });
          } else {
            take_inputs();
          }
          node.stats().begin();
          handle(e);
          node.stats().end();
        });
    node.stats().set_extra("estimator_samples", std::to_string(est.samples()));
    node.stats().set_extra("estimator_refused", std::to_string(est.refused()));
    node.stats().set_extra("no_geometry", std::to_string(no_geometry));
    node.stats().set_extra("refused_inputs", std::to_string(refused_inputs));
    return 0;
  }
};

AugmentNode::AugmentNode(meridian::node::Node& node, const std::string& method)
    : impl_(std::make_unique<Impl>(node, method)) {}
AugmentNode::~AugmentNode() = default;
int AugmentNode::run() { return impl_->run(); }

}  // namespace meridian::augment
