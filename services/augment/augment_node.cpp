// Augment node: G_f per axis on each track error, frozen unless the servo is in AUGMENT and the error
// valid.
#include "augment_node.hpp"

#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <cmath>

#include "augment_core.hpp"

namespace meridian::augment {

using namespace std::chrono_literals;
namespace msg = meridian::msg;
namespace topic = meridian::dds::topic;
using meridian::node::Await;

struct AugmentNode::Impl {
  meridian::node::Node& node;
  std::string antenna;
  std::array<AugmentFilter, 2> filter;
  meridian::dds::Reader<msg::TrackError> errors;
  meridian::dds::Reader<msg::ServoStatus> status;
  meridian::dds::Writer<msg::Correction> writer;
  meridian::node::Waiter waiter;  // track errors drive this loop, not clock ticks
  msg::Correction c;
  bool augmenting = false;
  bool have_status = false;
  std::uint64_t status_tick = 0;
  meridian::time::TaiNs status_tai = 0;

  explicit Impl(meridian::node::Node& n)
      : node(n),
        antenna(n.antenna()),
        errors(n.participant().reader<topic::TrackError>()),
        status(n.participant().reader<topic::ServoStatus>()),
        writer(n.participant().writer<topic::Correction>()) {
    const auto& s = n.station();
    const double period = 1.0 / n.rate_hz();
    const double kf = s.augment().crossover_rad_s() / 10.0;
    const double limit = s.augment().correction_limit_deg() * meridian::config::kDegToRad;
    filter = {AugmentFilter(kf, period, limit), AugmentFilter(kf, period, limit)};
    spdlog::info("meridian-augment: K_f {:.4f} rad/s at {:.1f} Hz", kf, 1.0 / period);
    n.prepare(waiter);
    waiter.add(errors).add(status);
    c.antenna(antenna);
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

  void handle(const msg::TrackError& e) {
    const bool integrate = augmenting && e.valid();
    for (std::size_t i = 0; i < 2; ++i) {
      c.correction_rad()[i] = filter[i].step(e.error_rad()[i], integrate);
      c.rate_rad_s()[i] = integrate ? filter[i].rate() : 0.0;
    }
    c.tai_ns(e.tai_ns());
    c.seq(c.seq() + 1);
    c.tick(e.tick());
    c.valid(std::isfinite(c.correction_rad()[0]) && std::isfinite(c.correction_rad()[1]));
    c.frozen(!integrate);
    writer.write(c);
    node.state().set(integrate ? msg::SERVICE_ENABLED : msg::SERVICE_STANDBY,
                     integrate ? "integrating"
                               : (augmenting ? "frozen: track error invalid" : "frozen: servo not in AUGMENT"));
  }

  int run() {
    node.state().set(msg::SERVICE_STANDBY, "frozen: servo not in AUGMENT");
    auto& clock = node.clock();
    node.run_on_samples(waiter, errors, [&] { take_status(); }, [&](const msg::TrackError& e) {
      // The servo's mode as of the tick before (its status of tick k-1): in lockstep waited for as long as
      // the servo lives, so that the filter integrates on the same ticks in every run.
      if (clock.lockstep() && e.tick() > 0 && status.matched() > 0) {
        const auto out = clock.await(
            waiter, [&] { take_status(); }, [&] { return have_status && status_tick + 1 >= e.tick(); },
            [&] { return status.alive_writers() > 0; }, std::chrono::steady_clock::time_point::max());
        if (out != Await::kReady) node.stats().late_input();
      }
      node.stats().begin();
      handle(e);
      node.stats().end();
    });
    return 0;
  }
};

AugmentNode::AugmentNode(meridian::node::Node& node) : impl_(std::make_unique<Impl>(node)) {}
AugmentNode::~AugmentNode() = default;
int AugmentNode::run() { return impl_->run(); }

}  // namespace meridian::augment
