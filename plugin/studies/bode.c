/* bode.c -- the frequency response of a linear model at a list of
 * frequencies (hydrotherm_studies.h): magnitude, phase unwrapped from the
 * lowest frequency up, and the time lag -phase/w that `hydrotherm lag`
 * measures on the nonlinear plant. */
#include <math.h>
#include <stdio.h>

#include "ht_base.h" /* ht_format_error */
#include "hydrotherm/hydrotherm_linear.h"
#include "hydrotherm/hydrotherm_studies.h"

#define BODE_PI 3.14159265358979323846

void ht_bode_freqs(double a, double b, int n, double* f) {
  for (int i = 0; i < n; ++i) f[i] = n == 1 ? a : a * pow(b / a, (double)i / (double)(n - 1));
}

int ht_bode_response(const ht_linear* l, int iu, int iy, const double* freq_Hz, int n,
                     ht_bode_point* pts, char* err, size_t errlen) {
  double prev = NAN;
  for (int k = 0; k < n; ++k) {
    const double w = 2.0 * BODE_PI * freq_Hz[k];
    double re, im;
    if (ht_linear_freqresp(l, iu, iy, w, &re, &im) != HT_OK) {
      ht_format_error(err, errlen, "(j w I - A) is singular at %g Hz", freq_Hz[k]);
      return k;
    }
    double ph = atan2(im, re);
    if (isfinite(prev)) {
      while (ph - prev > BODE_PI) ph -= 2.0 * BODE_PI;
      while (ph - prev < -BODE_PI) ph += 2.0 * BODE_PI;
    }
    prev = ph;
    const double mag = hypot(re, im);
    pts[k] = (ht_bode_point){.freq_Hz = freq_Hz[k],
                             .magnitude = mag,
                             .magnitude_dB = 20.0 * log10(mag),
                             .phase_deg = ph * 180.0 / BODE_PI,
                             .lag_s = -ph / w};
  }
  return n;
}
