// Mount geometry: topocentric directions <-> axis angles for AZEL and XY mounts, and the TPOINT-style
// pointing model applied between them. Pure; safe in the periodic path.
#pragma once
#include <array>

namespace meridian::pointing {

/// Unit vector in the topocentric East, North, Up frame.
struct Direction {
  double e = 0.0, n = 0.0, u = 1.0;
};

Direction direction_from_azel(double az_rad, double el_rad);
/// Azimuth in (-pi, pi], north through east; elevation in [-pi/2, pi/2].
void azel_from_direction(const Direction& d, double& az_rad, double& el_rad);
/// The 1972 report's X/Y (X = atan(E/V), Y = asin(N)): the X axis lies north-south on the horizon.
Direction direction_from_xy(double x_rad, double y_rad);
void xy_from_direction(const Direction& d, double& x_rad, double& y_rad);
/// Angle between two directions (rad), accurate near zero.
double separation(const Direction& a, const Direction& b);

enum class MountKind { kAzEl = 1, kXy = 2 };

/// Axis angles of a direction. AZEL: axis 1 azimuth (taken the whole number of turns nearest
/// `axis1_near_rad`, for the cable wrap), axis 2 elevation; with `over_the_top` the other branch
/// (az + pi, pi - el). XY: (X, Y), axis1_near and over_the_top unused.
std::array<double, 2> axes_from_direction(MountKind kind, const Direction& d, double axis1_near_rad = 0.0,
                                          bool over_the_top = false);
/// The direction the mechanical axis points at for axis angles (either branch).
Direction direction_from_axes(MountKind kind, double axis1_rad, double axis2_rad);

/// TPOINT-style terms (radians), with TPOINT's sign convention: the axis demand is the true position
/// plus the correction,
///   d1 = -IA - CA sec(a2) - NPAE tan(a2) - AN sin(a1) tan(a2) - AW cos(a1) tan(a2)
///   d2 = +IE - AN cos(a1) + AW sin(a1) + ECEC cos(a2) - TF cos(a2)
/// where (a1, a2) = (A, E) on an AZEL mount. On an XY mount the X axis takes azimuth's place and Y
/// elevation's (an X-Y mount is an alt-az mount whose primary axis lies on the horizon); AN and AW are then
/// the tilts of the X axis. ECEC and TF are the same function of a2 (TPOINT keeps both; fit one).
struct PointingModel {
  double ia = 0, ie = 0, ca = 0, npae = 0, an = 0, aw = 0, ecec = 0, tf = 0;
  bool empty() const {
    return ia == 0 && ie == 0 && ca == 0 && npae == 0 && an == 0 && aw == 0 && ecec == 0 && tf == 0;
  }
};

/// True axis angles -> demanded (encoder) angles.
std::array<double, 2> apply_model(const PointingModel& m, const std::array<double, 2>& true_axes);
/// Encoder angles -> true axis angles: the inverse of apply_model by fixed-point iteration (the terms are
/// small); exact to 1e-12 rad away from the a2 = +-90 deg singularity.
std::array<double, 2> invert_model(const PointingModel& m, const std::array<double, 2>& encoder_axes);

/// Atmospheric refraction lifts a geometric direction: zenith distance z -> z - (A tan z + B tan^3 z),
/// ERFA's refco coefficients. Below 3 degrees the correction is held at its 3-degree value.
Direction refract(const Direction& geometric, double refa_rad, double refb_rad);

}  // namespace meridian::pointing
