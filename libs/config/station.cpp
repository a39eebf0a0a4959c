// Station file validation: every check names the field and where it was written.
#include "config/station.hpp"

#include <cmath>
#include <filesystem>

#include "config/text_proto.hpp"
#include "control/compensator.hpp"

namespace meridian::config {

namespace {
bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

void validate(const TextProtoFile& file, const Station& s) {
  if (s.name().empty())
    throw file.error("name", "missing: the station needs a name (the antenna key on every topic)");
  const auto& site = s.site();
  if (!s.has_site()) throw file.error("site", "missing");
  if (!std::isfinite(site.latitude_deg()) || std::abs(site.latitude_deg()) > 90.0)
    throw file.error("site.latitude_deg", "must be within [-90, 90] degrees");
  if (!std::isfinite(site.longitude_deg()) || site.longitude_deg() < -180.0 || site.longitude_deg() > 360.0)
    throw file.error("site.longitude_deg", "must be within [-180, 360] degrees");
  if (!std::isfinite(site.height_m()) || site.height_m() < -500.0 || site.height_m() > 9000.0)
    throw file.error("site.height_m", "must be within [-500, 9000] m");
  if (!std::isfinite(site.elevation_mask_deg()) || site.elevation_mask_deg() < -5.0 ||
      site.elevation_mask_deg() >= 90.0)
    throw file.error("site.elevation_mask_deg", "must be within [-5, 90) degrees");
  if (s.mount().type() == MOUNT_UNSET) throw file.error("mount.type", "missing: AZEL or XY");
  if (s.mount().axis_size() != 2)
    throw file.error("mount.axis",
                     "exactly two axes are needed, found " + std::to_string(s.mount().axis_size()));
  for (int i = 0; i < 2; ++i) {
    const auto& a = s.mount().axis(i);
    const std::string p = "mount.axis[" + std::to_string(i) + "].";
    if (!std::isfinite(a.min_deg()) || !std::isfinite(a.max_deg()) || !(a.min_deg() < a.max_deg()))
      throw file.error(p + "max_deg", "software limits need min_deg < max_deg, both finite");
    if (!finite_positive(a.max_rate_deg_s())) throw file.error(p + "max_rate_deg_s", "must be > 0");
    if (!finite_positive(a.max_accel_deg_s2())) throw file.error(p + "max_accel_deg_s2", "must be > 0");
    if (!(a.stow_deg() >= a.min_deg() && a.stow_deg() <= a.max_deg()))
      throw file.error(p + "stow_deg", "must lie within the software limits");
    if (!finite_positive(a.limit_switch_margin_deg()) ||
        !(a.end_stop_margin_deg() > a.limit_switch_margin_deg()))
      throw file.error(p + "end_stop_margin_deg",
                       "end stops must lie beyond the limit switches (margins > 0)");
  }
  const auto& sv = s.servo();
  if (!std::isfinite(sv.rate_hz()) || sv.rate_hz() < 1.0 || sv.rate_hz() > 2000.0)
    throw file.error("servo.rate_hz", "must be within [1, 2000] Hz");
  const double period = 1.0 / sv.rate_hz();
  struct Corner {
    const char* field;
    double tau;
  };
  for (const Corner c : {Corner{"servo.a_lag_s", sv.a_lag_s()}, Corner{"servo.b_lead_s", sv.b_lead_s()},
                         Corner{"servo.b_lag_s", sv.b_lag_s()}, Corner{"servo.c_lead_s", sv.c_lead_s()}}) {
    if (!finite_positive(c.tau)) throw file.error(c.field, "time constant must be > 0 s");
    if (period / (2.0 * c.tau) >= M_PI / 2.0)
      throw file.error(c.field, "corner frequency is above the Nyquist frequency of servo.rate_hz");
  }
  for (const auto& [field, v] :
       {std::pair{"servo.a_gain", sv.a_gain()}, std::pair{"servo.b_gain", sv.b_gain()},
        std::pair{"servo.c_gain", sv.c_gain()}, std::pair{"servo.position_gain", sv.position_gain()},
        std::pair{"servo.tach_gain_v_rad_s", sv.tach_gain_v_rad_s()},
        std::pair{"servo.drive_limit_ma", sv.drive_limit_ma()}}) {
    if (!finite_positive(v)) throw file.error(field, "must be > 0");
  }
  if (!std::isfinite(sv.rate_feedback_gain()) || sv.rate_feedback_gain() < 0.0)
    throw file.error("servo.rate_feedback_gain", "must be >= 0");
  if (!finite_positive(sv.stale_hold_s()) || !(sv.stale_brake_s() > sv.stale_hold_s()))
    throw file.error("servo.stale_brake_s", "needs 0 < stale_hold_s < stale_brake_s");
  if (!(sv.lockstep_guard_s() >= 1.0 && sv.lockstep_guard_s() <= 3600.0))
    throw file.error("servo.lockstep_guard_s", "must be within [1, 3600] s");
  if (s.plant().axis_size() > 2) throw file.error("plant.axis", "at most two entries (one per axis)");
  for (int i = 0; i < s.plant().axis_size(); ++i) {
    const auto& pa = s.plant().axis(i);
    const std::string p = "plant.axis[" + std::to_string(i) + "].";
    const auto* d = pa.GetDescriptor();
    const auto* r = pa.GetReflection();
    for (int f = 0; f < d->field_count(); ++f) {
      const auto* fd = d->field(f);
      if (fd->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE) continue;
      const double v = r->GetDouble(pa, fd);
      const bool may_be_zero =
          fd->name().find("ripple") != std::string::npos || fd->name().find("noise") != std::string::npos ||
          fd->name().find("offset") != std::string::npos || fd->name().find("leakage") != std::string::npos ||
          fd->name().find("damping") != std::string::npos;
      if (!std::isfinite(v) || v < 0.0 || (!may_be_zero && v == 0.0))
        throw file.error(p + fd->name(), may_be_zero ? "must be finite and >= 0" : "must be finite and > 0");
    }
    if (pa.static_friction_nm() < pa.coulomb_friction_nm())
      throw file.error(p + "static_friction_nm", "breakaway friction must be >= Coulomb friction");
    if (pa.encoder_bits() < 8 || pa.encoder_bits() > 32)
      throw file.error(p + "encoder_bits", "must be within [8, 32]");
  }
  if (s.plant().rate_hz() < 1000 || s.plant().rate_hz() > 20000)
    throw file.error("plant.rate_hz", "the plant integrates at 1000 to 20000 Hz");
  if (s.hardware().port() == 0 || s.hardware().port() > 65535)
    throw file.error("hardware.port", "must be within [1, 65535]");
  const auto& w = s.weather();
  if (!std::isfinite(w.pressure_hpa()) || w.pressure_hpa() < 0 || w.pressure_hpa() > 1200)
    throw file.error("weather.pressure_hpa", "must be within [0, 1200] hPa (0: no refraction)");
  if (!std::isfinite(w.temperature_c()) || w.temperature_c() < -80 || w.temperature_c() > 60)
    throw file.error("weather.temperature_c", "must be within [-80, 60] degC");
  if (!std::isfinite(w.relative_humidity()) || w.relative_humidity() < 0 || w.relative_humidity() > 1)
    throw file.error("weather.relative_humidity", "must be within [0, 1]");
  if (!std::isfinite(w.wavelength_um()) || w.wavelength_um() <= 0)
    throw file.error("weather.wavelength_um", "must be > 0");
  if (s.dds().domain() > 232) throw file.error("dds.domain", "DDS domain ids run from 0 to 232");
  const auto& pt = s.pointing();
  if (!std::isfinite(pt.keyhole_el_deg()) || pt.keyhole_el_deg() < 45 || pt.keyhole_el_deg() > 90)
    throw file.error("pointing.keyhole_el_deg", "must be within [45, 90] degrees");
  if (!std::isfinite(pt.plan_margin()) || pt.plan_margin() <= 0.1 || pt.plan_margin() > 1.0)
    throw file.error("pointing.plan_margin", "must be within (0.1, 1]");
  if (pt.encoder_correction_deg_size() != 0 && pt.encoder_correction_deg_size() != 2)
    throw file.error("pointing.encoder_correction_deg", "none or one value per axis (two)");
  for (double v : pt.encoder_correction_deg()) {
    if (!std::isfinite(v) || std::abs(v) > 5.0)
      throw file.error("pointing.encoder_correction_deg", "must be finite and within +-5 degrees");
  }
  if (!finite_positive(pt.scan_velocity_deg_s()) || pt.scan_velocity_deg_s() > 5.0)
    throw file.error("pointing.scan_velocity_deg_s", "must be within (0, 5] deg/s");
  if (!finite_positive(pt.scan_radius_deg()) || pt.scan_radius_deg() > 10.0)
    throw file.error("pointing.scan_radius_deg", "must be within (0, 10] degrees");
  for (const auto& [where, m] : {std::pair{"pointing.model.", &pt.model()},
                                 std::pair{"plant.mount_errors.", &s.plant().mount_errors()}}) {
    const auto* d = m->GetDescriptor();
    const auto* r = m->GetReflection();
    for (int f = 0; f < d->field_count(); ++f) {
      const double v = r->GetDouble(*m, d->field(f));
      if (!std::isfinite(v) || std::abs(v) > 3600.0)
        throw file.error(std::string(where) + d->field(f)->name(), "must be finite and within +-3600 arcsec");
    }
  }
}
}  // namespace

StationFile load_station(const std::string& path) {
  StationFile out;
  out.path = path;
  TextProtoFile file(path, out.station);
  validate(file, out.station);
  namespace fs = std::filesystem;
  fs::path prof(out.station.dds().profiles());
  if (prof.is_relative()) prof = fs::path(path).parent_path() / prof;
  out.profiles_path = prof.lexically_normal().string();
  if (!fs::exists(out.profiles_path))
    throw file.error("dds.profiles", "QoS profile file not found: " + out.profiles_path);
  return out;
}

meridian::config::Station parse_station_text(const std::string& name, const std::string& text) {
  meridian::config::Station s;
  TextProtoFile file(name, text, s);
  validate(file, s);
  return s;
}

meridian::control::AxisLimitsRad axis_limits_rad(const Station& station, int axis) {
  const auto& a = station.mount().axis(axis);
  return {a.min_deg() * kDegToRad, a.max_deg() * kDegToRad, a.max_rate_deg_s() * kDegToRad,
          a.max_accel_deg_s2() * kDegToRad};
}

PlantAxis plant_axis(const Station& station, int axis) {
  const auto& p = station.plant();
  if (p.axis_size() == 2) return p.axis(axis);
  if (p.axis_size() == 1) return p.axis(0);
  return PlantAxis{};
}

}  // namespace meridian::config
