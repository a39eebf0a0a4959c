// The simulated sky.
#include "truth/true_target.hpp"

#include <erfa.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "astro/circular_orbit.hpp"
#include "astro/elements.hpp"
#include "astro/env_predict.hpp"
#include "astro/sgp4.hpp"
#include "astro/sky.hpp"
#include "astro/topocentric.hpp"
#include "config/station.hpp"

namespace meridian::truth {

namespace ma = meridian::astro;
namespace mp = meridian::pointing;
using meridian::config::kDegToRad;

struct TrueTarget::Impl {
  enum class Kind { kTle, kStar, kCircular, kEnv, kFixed } kind = Kind::kTle;
  ma::GeodeticSite site;
  ma::Weather weather;
  double refa = 0, refb = 0;
  std::unique_ptr<ma::Sgp4> sat;
  double ra = 0, dec = 0;
  ma::CircularOrbit orbit;
  std::vector<ma::PredictPoint> env_rows;
  double time_error_s = 0;
  double time_error_rate = 0;  // s/s from the epoch
  meridian::time::TaiNs epoch = 0;
  std::array<double, 2> misalign{0, 0};
  mp::MountKind mount = mp::MountKind::kAzEl;
  mp::PointingModel errors;
  std::vector<std::pair<double, double>> blank;
  double noise_mrad = -1.0;
  mp::Direction fixed;  // kFixed: where it stands (a tower is near: no refraction)
  std::array<double, 2> rf_axes(double a1, double a2) const {
    const auto t = mp::invert_model(errors, {a1, a2});
    const double c = std::max(1e-6, std::abs(std::cos(t[1])));
    return {t[0] + misalign[0] / c, t[1] + misalign[1]};
  }
};

TrueTarget::TrueTarget(const meridian::scenario::TruthSpec& spec, const meridian::config::Station& st)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.site = {st.site().latitude_deg() * kDegToRad, st.site().longitude_deg() * kDegToRad,
            st.site().height_m()};
  const auto& w = st.weather();
  m.weather = {w.pressure_hpa(), w.temperature_c(), w.relative_humidity(), w.wavelength_um()};
  if (w.pressure_hpa() > 0)
    eraRefco(w.pressure_hpa(), w.temperature_c(), w.relative_humidity(), w.wavelength_um(), &m.refa, &m.refb);
  m.mount = st.mount().type() == meridian::config::XY ? mp::MountKind::kXy : mp::MountKind::kAzEl;
  constexpr double kArcsec = kDegToRad / 3600.0;
  const auto& e = st.plant().mount_errors();
  m.errors = {e.ia_arcsec() * kArcsec,   e.ie_arcsec() * kArcsec, e.ca_arcsec() * kArcsec,
              e.npae_arcsec() * kArcsec, e.an_arcsec() * kArcsec, e.aw_arcsec() * kArcsec,
              e.ecec_arcsec() * kArcsec, e.tf_arcsec() * kArcsec};
  const auto& tr = spec.truth();
  if (!std::isfinite(tr.time_error_s()) || std::abs(tr.time_error_s()) > 600)
    throw std::runtime_error("truth.time_error_s: must be finite, within +-600 s");
  m.time_error_s = tr.time_error_s();
  if (!std::isfinite(tr.time_error_rate()) || std::abs(tr.time_error_rate()) > 0.01)
    throw std::runtime_error("truth.time_error_rate: must be finite, within +-0.01 s/s");
  m.time_error_rate = tr.time_error_rate();
  if (tr.rf_misalignment_deg_size() != 0 && tr.rf_misalignment_deg_size() != 2)
    throw std::runtime_error("truth.rf_misalignment_deg: none or two values");
  for (int i = 0; i < tr.rf_misalignment_deg_size(); ++i) {
    if (!std::isfinite(tr.rf_misalignment_deg(i)) || std::abs(tr.rf_misalignment_deg(i)) > 5)
      throw std::runtime_error("truth.rf_misalignment_deg: must be finite, within +-5 deg");
    m.misalign[static_cast<std::size_t>(i)] = tr.rf_misalignment_deg(i) * kDegToRad;
  }
  for (const auto& b : tr.signal_loss()) {
    if (!(b.to_s() > b.from_s())) throw std::runtime_error("truth.signal_loss: needs from_s < to_s");
    m.blank.push_back({b.from_s(), b.to_s()});
  }
  if (tr.has_receiver_noise_mrad()) {
    if (!std::isfinite(tr.receiver_noise_mrad()) || tr.receiver_noise_mrad() < 0 ||
        tr.receiver_noise_mrad() > 50)
      throw std::runtime_error("truth.receiver_noise_mrad: must be within [0, 50]");
    m.noise_mrad = tr.receiver_noise_mrad();
  }
  const auto& t = spec.target();
  const meridian::time::TaiNs epoch = meridian::time::parse_iso_utc(spec.epoch_utc());
  m.epoch = epoch;
  name_ = t.name();
  const int kinds = (t.has_tle() ? 1 : 0) + (t.has_ra_deg() || t.has_dec_deg() ? 1 : 0) +
                    (t.has_circular() ? 1 : 0) + (t.has_env() ? 1 : 0) + (t.has_fixed() ? 1 : 0) +
                    (t.has_xy() ? 1 : 0);
  if (kinds != 1)
    throw std::runtime_error("target: exactly one of tle, ra_deg/dec_deg, circular, env, xy, fixed");
  if (t.has_tle()) {
    m.kind = Impl::Kind::kTle;
    const auto sets = ma::parse_tle("target.tle", t.tle());
    if (sets.empty()) throw std::runtime_error("target.tle: no element set");
    m.sat = std::make_unique<ma::Sgp4>(sets.front());
    if (m.sat->init_error() != ma::Sgp4Error::kNone)
      throw std::runtime_error(std::string("target.tle: SGP4: ") + ma::sgp4_error_text(m.sat->init_error()));
    if (name_.empty()) name_ = sets.front().name;
  } else if (t.has_circular()) {
    m.kind = Impl::Kind::kCircular;
    const auto& c = t.circular();
    if (!(c.height_km() > 80 && c.height_km() < 50000))
      throw std::runtime_error("target.circular.height_km: 80..50000");
    m.orbit.height_km = c.height_km();
    m.orbit.cross_track_km = c.cross_track_km();
    m.orbit.track_az_rad = c.track_az_deg() * kDegToRad;
    m.orbit.tca = epoch + meridian::time::nanoseconds(c.tca_s());
  } else if (t.has_fixed()) {
    m.kind = Impl::Kind::kFixed;
    const auto& f = t.fixed();
    if (!std::isfinite(f.az_deg()) || !std::isfinite(f.el_deg()) || std::abs(f.el_deg()) > 90)
      throw std::runtime_error("target.fixed: az_deg and el_deg finite, |el_deg| <= 90");
    m.fixed = mp::direction_from_azel(f.az_deg() * kDegToRad, f.el_deg() * kDegToRad);
  } else if (t.has_env()) {
    m.kind = Impl::Kind::kEnv;
    m.env_rows = ma::predict_table_from_env(ma::parse_env("target.env", t.env()));
  } else if (t.has_xy()) {
    // The message's own angles, interpolated as the predict service does: the truth is what it says.
    m.kind = Impl::Kind::kEnv;
    m.env_rows = ma::predict_table_from_xy(ma::parse_xy("target.xy", t.xy()));
  } else {
    m.kind = Impl::Kind::kStar;
    if (!t.has_ra_deg() || !t.has_dec_deg() || !std::isfinite(t.ra_deg()) || std::abs(t.dec_deg()) > 90)
      throw std::runtime_error("target: a star needs ra_deg and dec_deg (|dec| <= 90)");
    m.ra = t.ra_deg() * kDegToRad;
    m.dec = t.dec_deg() * kDegToRad;
  }
}

TrueTarget::~TrueTarget() = default;

void TrueTarget::set_epoch(meridian::time::TaiNs epoch) {
  auto& m = *impl_;
  constexpr meridian::time::TaiNs kDayNs = 86400LL * meridian::time::kNsPerSecond;
  if (epoch < m.epoch - kDayNs || epoch > m.epoch + kDayNs)
    throw std::invalid_argument("scenario time 0 " + meridian::time::iso_utc(epoch) +
                                " is more than a day from the truth's epoch " +
                                meridian::time::iso_utc(m.epoch));
  if (m.kind == Impl::Kind::kCircular) m.orbit.tca += epoch - m.epoch;
  m.epoch = epoch;
}

meridian::time::TaiNs TrueTarget::epoch() const { return impl_->epoch; }

bool TrueTarget::direction(meridian::time::TaiNs t, mp::Direction& out) const {
  const auto& m = *impl_;
  const double drift =
      m.time_error_rate == 0 ? 0.0 : m.time_error_rate * meridian::time::seconds(t - m.epoch);
  const meridian::time::TaiNs tt = t + meridian::time::nanoseconds(m.time_error_s + drift);
  switch (m.kind) {
    case Impl::Kind::kTle: {
      ma::PredictPoint p;
      if (ma::satellite_look(*m.sat, m.site, tt, p) != ma::Sgp4Error::kNone) return false;
      out = mp::refract(mp::direction_from_azel(p.az_rad, p.el_rad), m.refa, m.refb);
      return true;
    }
    case Impl::Kind::kCircular: {
      const auto p = ma::circular_look(m.orbit, tt);
      out = mp::refract(mp::direction_from_azel(p.az_rad, p.el_rad), m.refa, m.refb);
      return true;
    }
    case Impl::Kind::kStar: {
      const auto p = ma::star_look(m.ra, m.dec, 0, 0, m.site, tt, m.weather);  // apparent (refracted)
      out = mp::direction_from_azel(p.az_rad, p.el_rad);
      return true;
    }
    case Impl::Kind::kFixed:
      out = m.fixed;
      return true;
    case Impl::Kind::kEnv: {
      // The 1972 report's Lagrange interpolation to 1 s, then linear between the seconds (ENV passes are
      // slow: omega^2 dt^2 / 8 stays below 1e-7 rad for rates under 1 mrad/s).
      if (m.env_rows.size() < 2 || tt < m.env_rows.front().tai || tt > m.env_rows.back().tai) return false;
      const double s = meridian::time::seconds(tt - m.env_rows.front().tai);
      const auto k = std::min(static_cast<std::size_t>(s), m.env_rows.size() - 2);
      const double f = s - static_cast<double>(k);
      const auto a = mp::direction_from_azel(m.env_rows[k].az_rad, m.env_rows[k].el_rad);
      const auto b = mp::direction_from_azel(m.env_rows[k + 1].az_rad, m.env_rows[k + 1].el_rad);
      mp::Direction d{a.e + f * (b.e - a.e), a.n + f * (b.n - a.n), a.u + f * (b.u - a.u)};
      const double n = std::sqrt(d.e * d.e + d.n * d.n + d.u * d.u);
      out = mp::refract({d.e / n, d.n / n, d.u / n}, m.refa, m.refb);
      return true;
    }
  }
  return false;
}

mp::Direction TrueTarget::rf_axis(double a1, double a2) const {
  // The encoder reads the axis angles; the mechanical axis points where the mount's true geometric
  // errors put it (the inverse of the model that would correct them); the RF axis is off that by the
  // misalignment, across axis 2 on the sky and along it.
  const auto b = impl_->rf_axes(a1, a2);
  return mp::direction_from_axes(impl_->mount, b[0], b[1]);
}

void TrueTarget::offsets(double a1, double a2, const mp::Direction& d, double& dx, double& dy) const {
  const auto b = impl_->rf_axes(a1, a2);
  const double h = 1e-6;
  auto unit = [](const mp::Direction& p, const mp::Direction& q) {
    mp::Direction u{p.e - q.e, p.n - q.n, p.u - q.u};
    const double n = std::sqrt(u.e * u.e + u.n * u.n + u.u * u.u);
    return mp::Direction{u.e / n, u.n / n, u.u / n};
  };
  const auto k = impl_->mount;
  const auto u1 =
      unit(mp::direction_from_axes(k, b[0] + h, b[1]), mp::direction_from_axes(k, b[0] - h, b[1]));
  const auto u2 =
      unit(mp::direction_from_axes(k, b[0], b[1] + h), mp::direction_from_axes(k, b[0], b[1] - h));
  dx = std::asin(std::clamp(d.e * u1.e + d.n * u1.n + d.u * u1.u, -1.0, 1.0));
  dy = std::asin(std::clamp(d.e * u2.e + d.n * u2.n + d.u * u2.u, -1.0, 1.0));
  const auto r = mp::direction_from_axes(k, b[0], b[1]);
  if (d.e * r.e + d.n * r.n + d.u * r.u < 0) dx = dy = M_PI / 2;  // behind the antenna
}

bool TrueTarget::blanked(double t_s) const {
  for (const auto& [a, b] : impl_->blank)
    if (t_s >= a && t_s < b) return true;
  return false;
}

double TrueTarget::noise_override_mrad() const { return impl_->noise_mrad; }

}  // namespace meridian::truth
