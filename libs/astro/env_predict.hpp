// ENV predict vectors and the USB X/Y acquisition message of the 1972 report (section 3.3): the text
// formats, the ENV -> X/Y, range, range-rate, azimuth, elevation conversions, and the Lagrange five-point
// interpolation (eqs. 3.6-3.8) with its sliding window and normalised time, to one value a second. Pure.
#pragma once
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "time/tai.hpp"

namespace meridian::astro {

/// A refused predict file: what() is "file:line: field: reason".
class PredictFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Topocentric East, North, Vertical position of the target, km, at a TAI time.
struct EnvVector {
  meridian::time::TaiNs tai = 0;
  double e_km = 0, n_km = 0, v_km = 0;
};

struct EnvPredict {
  std::string satellite;           // from the "satellite" header, may be empty
  int spacing_min = 0;             // T_q, whole minutes, 1..20
  std::vector<EnvVector> vectors;  // at most 75, equally spaced
};

/// An X/Y acquisition message entry (USB antennas): angles in radians.
struct XyPoint {
  meridian::time::TaiNs tai = 0;
  double x_rad = 0, y_rad = 0;
};

struct XyAcquisition {
  std::string satellite;
  int spacing_min = 0;
  std::vector<XyPoint> points;
};

/// Parses the ENV text format (see libs/astro/README.md). Throws PredictFileError naming file, line and
/// field. Start-up only.
EnvPredict parse_env(const std::string& name, const std::string& text);
EnvPredict load_env(const std::string& path);
/// Parses the X/Y acquisition format. Same errors.
XyAcquisition parse_xy(const std::string& name, const std::string& text);

/// The 1972 report's conversions of one vector: X = atan(E/V), Y = atan(N / sqrt(E^2 + V^2)), R, A =
/// atan(E/N), E = atan(V / sqrt(E^2 + N^2)), each in its right quadrant. Azimuth in [0, 2 pi).
struct Look {
  double x_rad = 0, y_rad = 0, az_rad = 0, el_rad = 0, range_km = 0;
};
Look look_from_env(double e_km, double n_km, double v_km);
/// The direction back from X/Y (unit ENV vector), for az/el of an X/Y message.
Look look_from_xy(double x_rad, double y_rad);

/// Eq. (3.8): the power-series coefficients b0..b4 of the five-point Lagrange polynomial through
/// a0..a4 = X(t = -2..2).
std::array<double, 5> lagrange5_coefficients(const std::array<double, 5>& a);
/// x(t) = b0 + b1 t + b2 t^2 + b3 t^3 + b4 t^4 and its derivative dx/dt.
double lagrange5_value(const std::array<double, 5>& b, double t);
double lagrange5_derivative(const std::array<double, 5>& b, double t);

/// Resamples equally spaced values (spacing spacing_min minutes, first at t0) at one a second with the
/// report's sliding window: each window of five points serves t = n/(60 T_q) - 1/2, n = 0..60 T_q - 1,
/// about its centre, then drops its first point and takes the next. The first and last windows also
/// serve the two end intervals (t from -2 and to +2). Returns values (and rates per second) from t0 to the
/// last point inclusive. Needs at least five points.
struct Resampled {
  meridian::time::TaiNs t0 = 0;
  std::vector<double> value;
  std::vector<double> rate_per_s;
};
Resampled lagrange5_resample(const std::vector<double>& values, int spacing_min, meridian::time::TaiNs t0);

/// One second of a predict table.
struct PredictPoint {
  meridian::time::TaiNs tai = 0;
  double az_rad = 0, el_rad = 0, x_rad = 0, y_rad = 0, range_km = 0, range_rate_km_s = 0;
};

/// How ENV vectors become a 1 s table.
enum class EnvInterpolation {
  kVector,  // the E, N, V components by the five-point formula, then the angles and range of the vector
  kAngles,  // the 1972 report's method: X, Y and R converted first, then each interpolated (the reference)
};

/// ENV vectors to a 1 s predict table by lagrange5_resample. kVector (the default): az/el, X/Y and range
/// from the interpolated vector, range rate from its derivative (r . dr/dt / |r|). kAngles: X, Y and R
/// interpolated, az/el from the interpolated X/Y, range rate from the polynomial of R.
std::vector<PredictPoint> predict_table_from_env(const EnvPredict& env,
                                                 EnvInterpolation how = EnvInterpolation::kVector);

/// What the five-point interpolation errs by, estimated from the points themselves: the formula's error
/// is f^(5) h^5 pi(t) / 5!, the fifth difference of the points is f^(5) h^5, and |pi(t)| <= 1.406 over
/// the interval a window serves, so the largest fifth difference times 1.406 / 120. Of the angles (on the
/// sky: X weighted by cos Y) for kAngles, of the direction (the vector's over its range) for kVector;
/// radians. The end windows, which also serve two intervals beyond their centre, may err up to 2.3 times
/// more. NaN with fewer than six points (no fifth difference: the error cannot be told).
double env_interpolation_error(const EnvPredict& env, EnvInterpolation how);
/// The same for an X/Y acquisition message (angles only: always the angle interpolation).
double xy_interpolation_error(const XyAcquisition& xy);
/// An X/Y acquisition message to a 1 s table (no range).
std::vector<PredictPoint> predict_table_from_xy(const XyAcquisition& xy);

}  // namespace meridian::astro
