// Open-loop frequency response of the 20 Hz position loop closed around the simulated antenna,
// measured by injection at the servo's encoder input; prints Bode points, crossover and margins.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "closed_loop.hpp"

namespace ms = meridian::servo;

int main(int argc, char** argv) {
  const double rate = argc > 1 ? std::atof(argv[1]) : 20.0;
  auto fresh = [&] {
    auto loop = std::make_unique<meridian::testing::ClosedLoop>(std::string(), rate);
    loop->request(ms::ServoMode::kManualPosition, 0.1745, 0.349);
    return loop;
  };
  const double amp = 0.05 * M_PI / 180;
  std::printf("# servo rate %.0f Hz; L(jw) measured at the encoder input, amplitude 0.05 deg\n", rate);
  std::printf("%10s %10s %10s\n", "w_rad_s", "|L|_dB", "phase_deg");
  double wc = 0, pm = 0, w180 = 0, gm_db = 0, prev_mag = 0, prev_ph = 0, prev_w = 0, peak_res = 0;
  for (double w = 0.5; w <= 0.95 * M_PI * rate && w <= 60.0; w *= 1.12) {
    auto loop = fresh();
    const auto L = loop->loop_gain(w, amp);
    const double mag = std::abs(L);
    double ph = std::arg(L) * 180 / M_PI;
    if (ph > 0) ph -= 360;  // unwrap: the loop lags by more than 180 deg past the crossover
    std::printf("%10.3f %10.2f %10.1f\n", w, 20 * std::log10(mag), ph);
    if (prev_w > 0 && prev_mag >= 1.0 && mag < 1.0 && wc == 0) {
      const double f = (prev_mag - 1.0) / (prev_mag - mag);
      wc = prev_w + f * (w - prev_w);
      pm = 180 + prev_ph + f * (ph - prev_ph);
    }
    if (prev_w > 0 && prev_ph > -180 && ph <= -180 && w180 == 0) {
      const double f = (prev_ph + 180) / (prev_ph - ph);
      w180 = prev_w + f * (w - prev_w);
      gm_db = -20 * std::log10(prev_mag + f * (mag - prev_mag));
    }
    if (w > 25 && w < 40) peak_res = std::max(peak_res, mag);
    prev_mag = mag;
    prev_ph = ph;
    prev_w = w;
  }
  std::printf(
      "{\"servo_rate_hz\":%.0f,\"crossover_rad_s\":%.3f,\"phase_margin_rad\":%.3f,\"phase_margin_deg\":%.1f,"
      "\"phase_crossover_rad_s\":%.2f,\"gain_margin_db\":%.1f,\"structural_peak_25_40_rad_s\":%.3f}\n",
      rate, wc, pm * M_PI / 180, pm, w180, gm_db, peak_res);
  return 0;
}
