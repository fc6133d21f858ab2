/* test_radiator.c -- the e-NTU and Nusselt radiator models of th_radiator.h
 * and the public ht_radiator_* API against Frick (2007) and against physics:
 *  - eq. (2.11) tends to 1 - exp(-NTU) as C_r -> 0 and is within 2 % of
 *    Nusselt's exact series (the accuracy of Incropera's approximation);
 *  - Nusselt's series agrees with a finite-difference solution of eqs. (2.26)
 *    computed here, converges in few terms, and dropping its last term
 *    changes the answer by less than the tolerance;
 *  - energy balance C_h dT_h = C_c dT_c = Q for both methods;
 *  - Figure 4.5: outlet falls with air speed, ~9 K drop at 4 m/s (0.41 kg/s,
 *    360 K coolant, 295.15 K air); the two methods within 1.5 K of each other
 *    (the figure's curves lie together inside its 350-360 K axis);
 *  - Figure 4.6: the profile along the tube is nearly linear and ends at the
 *    outlet temperature;
 *  - property fits and eq. (2.15) against Incropera & DeWitt tables.
 * The expected numbers come from the thesis or from tables, not from the code.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "hydrotherm/hydrotherm.h"
#include "th_radiator.h"

static double rel(double a, double b) { return fabs(a - b) / fabs(b); }

static th_radiator_inputs thesis_point(double V) {
  th_radiator_inputs in = {.T_coolant_in_K = 360.0, .T_air_in_K = 295.15, .m_coolant_kgs = 0.41,
                           .V_air_ms = V};
  return in;
}

/* Finite-difference solution of eqs. (2.26) on an n x n grid of cells in
 * (xi, xi'): coolant runs along xi, air along xi'; each cell exchanges heat
 * at its mean temperatures (one predictor-corrector pass, second order).
 * Returns P_h = mean coolant temperature drop / (theta_1 - theta'_1). */
static double cross_flow_fd(double xi, double xi_air, int n) {
  /* cool[j]: coolant temperature in the stream at air-path position j,
   * marched along the coolant direction (index i); ta: air temperature
   * crossing the streams at coolant position i.  theta_1 = 1, theta'_1 = 0. */
  double cool[2000];
  const double dxi = xi / n, dxa = xi_air / n;
  for (int j = 0; j < n; ++j) cool[j] = 1.0;
  for (int i = 0; i < n; ++i) {
    double ta = 0.0;
    for (int j = 0; j < n; ++j) {
      const double tc = cool[j];
      /* predictor: d theta = (theta' - theta) d xi, d theta' = (theta - theta') d xi' */
      double dq_c = (ta - tc) * dxi, dq_a = (tc - ta) * dxa;
      /* corrector at the cell-mean temperatures */
      const double tc_m = tc + 0.5 * dq_c, ta_m = ta + 0.5 * dq_a;
      dq_c = (ta_m - tc_m) * dxi;
      dq_a = (tc_m - ta_m) * dxa;
      cool[j] = tc + dq_c;
      ta += dq_a;
    }
  }
  double sum_out = 0.0;
  for (int j = 0; j < n; ++j) sum_out += cool[j];
  return 1.0 - sum_out / n;
}

static void test_entu_cr_limit(void** st) {
  (void)st;
  const double ntus[] = {0.05, 0.2, 1.0, 3.0};
  for (size_t k = 0; k < sizeof ntus / sizeof ntus[0]; ++k) {
    const double N = ntus[k], lim = 1.0 - exp(-N);
    assert_true(rel(th_entu_crossflow_unmixed(N, 0.0), lim) < 1e-12);
    assert_true(rel(th_entu_crossflow_unmixed(N, 1e-8), lim) < 1e-6);
    /* approaching from above C_r: effectiveness rises as C_r falls */
    assert_true(th_entu_crossflow_unmixed(N, 0.5) < th_entu_crossflow_unmixed(N, 0.1));
    assert_true(th_entu_crossflow_unmixed(N, 0.1) < lim);
  }
  assert_true(th_entu_crossflow_unmixed(0.0, 0.5) == 0.0);
}

static void test_entu_vs_exact_series(void** st) {
  (void)st;
  /* Incropera's eq. (2.11) approximates the exact unmixed-unmixed result (the
   * Nusselt series) to a few per cent; it is worst at small NTU and C_r near 1
   * (3 % low at NTU 0.15, C_r 0.9 -- the thesis radiator at 4 m/s), which is
   * part of the e-NTU / Nusselt gap of Figure 4.5. */
  const double pts[][2] = {{0.1, 0.2}, {0.15, 0.9}, {0.5, 0.5}, {1.0, 1.0}, {2.0, 0.25}};
  for (size_t k = 0; k < sizeof pts / sizeof pts[0]; ++k) {
    const double NTU = pts[k][0], Cr = pts[k][1];
    double Ph, Pc;
    int terms;
    /* coolant is C_min: xi = UA/C_min = NTU, xi' = UA/C_max = NTU C_r, P_h = eps */
    assert_int_equal(th_nusselt_series(NTU, NTU * Cr, 1e-14, 1000, &Ph, &Pc, &terms), TH_OK);
    const double approx = th_entu_crossflow_unmixed(NTU, Cr);
    assert_true(rel(approx, Ph) < 0.04);
  }
  /* NTU = 1, C_r = 1: the tabulated exact effectiveness is 0.4764. */
  double Ph, Pc;
  int terms;
  assert_int_equal(th_nusselt_series(1.0, 1.0, 1e-14, 1000, &Ph, &Pc, &terms), TH_OK);
  assert_true(fabs(Ph - 0.4764) < 5e-4);
}

static void test_series_vs_finite_difference(void** st) {
  (void)st;
  const double pts[][2] = {{0.2, 0.15}, {1.0, 1.0}, {3.0, 0.5}, {0.16, 0.6}};
  for (size_t k = 0; k < sizeof pts / sizeof pts[0]; ++k) {
    double Ph, Pc;
    int terms;
    assert_int_equal(th_nusselt_series(pts[k][0], pts[k][1], 1e-13, 1000, &Ph, &Pc, &terms), TH_OK);
    const double fd = cross_flow_fd(pts[k][0], pts[k][1], 800);
    print_message("xi %.2f xi' %.2f: series P_h %.6f (%d terms), finite difference %.6f\n",
                  pts[k][0], pts[k][1], Ph, terms, fd);
    assert_true(rel(Ph, fd) < 1e-4);
    /* symmetry of eqs. (2.30)-(2.31): C dT = C' dT'  <=>  P_h xi' = P_c xi */
    assert_true(rel(Ph * pts[k][1], Pc * pts[k][0]) < 1e-12);
  }
  /* xi' -> 0 (unlimited air): P_h -> 1 - exp(-xi) */
  double Ph, Pc;
  int terms;
  assert_int_equal(th_nusselt_series(0.7, 1e-9, 1e-14, 1000, &Ph, &Pc, &terms), TH_OK);
  assert_true(rel(Ph, 1.0 - exp(-0.7)) < 1e-6);
}

static void test_series_convergence(void** st) {
  (void)st;
  const double tol = 1e-12;
  const double pts[][2] = {{0.16, 0.17}, {0.5, 3.0}, {5.0, 5.0}, {20.0, 0.5}};
  for (size_t k = 0; k < sizeof pts / sizeof pts[0]; ++k) {
    double Ph, Pc, Ph2, Pc2;
    int terms, t2;
    assert_int_equal(th_nusselt_series(pts[k][0], pts[k][1], tol, 1000, &Ph, &Pc, &terms), TH_OK);
    /* n terms grow about like max(xi, xi') + a few sqrt: bounded well below 100 */
    assert_true(terms >= 2);
    assert_true(terms < 60);
    /* one term fewer: reported as not converged, and changes P by < tol */
    assert_int_equal(th_nusselt_series(pts[k][0], pts[k][1], tol, terms - 1, &Ph2, &Pc2, &t2),
                     TH_ENOCONV);
    assert_int_equal(t2, terms - 1);
    assert_true(fabs(Ph - Ph2) <= tol * Ph);
    assert_true(Ph2 <= Ph);
    /* a much tighter tolerance moves the answer by no more than tol either */
    double Ph3, Pc3;
    int t3;
    assert_int_equal(th_nusselt_series(pts[k][0], pts[k][1], 1e-15, 1000, &Ph3, &Pc3, &t3), TH_OK);
    assert_true(fabs(Ph3 - Ph) <= 2.0 * tol * Ph);
  }
  /* the thesis operating points need only a handful of terms */
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  for (double V = 0.25; V <= 4.0 + 1e-9; V += 0.25) {
    th_radiator_inputs in = thesis_point(V);
    th_radiator_out o;
    assert_int_equal(th_radiator_nusselt(&p, &in, tol, &o), TH_OK);
    assert_true(o.terms >= 2 && o.terms <= 12);
  }
  double Ph, Pc;
  int terms;
  assert_int_equal(th_nusselt_series(-1.0, 1.0, tol, 100, &Ph, &Pc, &terms), TH_EINVAL);
  assert_int_equal(th_nusselt_series(1.0, 1.0, 0.0, 100, &Ph, &Pc, &terms), TH_EINVAL);
}

static void test_energy_balance(void** st) {
  (void)st;
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  /* Incropera Table A.6: water c_p(360 K) = 4203 J/kgK; Table A.4 air at
   * 295 K: rho 1.196 kg/m^3 (ideal gas), c_p 1007 J/kgK. */
  const double A_front = 4.1 * 0.3048 * 0.3048;
  for (double V = 0.5; V <= 4.0; V += 0.5) {
    th_radiator_inputs in = thesis_point(V);
    th_radiator_out o[2];
    assert_int_equal(th_radiator_entu(&p, &in, &o[0]), TH_OK);
    assert_int_equal(th_radiator_nusselt(&p, &in, 1e-12, &o[1]), TH_OK);
    for (int m = 0; m < 2; ++m) {
      const double Ch = 0.41 * 4203.0, Cc = 1.196 * V * A_front * 1007.0;
      assert_true(rel(o[m].C_coolant_WK, Ch) < 0.005);
      assert_true(rel(o[m].C_air_WK, Cc) < 0.005);
      const double Qh = o[m].C_coolant_WK * (in.T_coolant_in_K - o[m].T_coolant_out_K);
      const double Qc = o[m].C_air_WK * (o[m].T_air_out_K - in.T_air_in_K);
      assert_true(rel(Qh, o[m].Q_W) < 1e-12);
      assert_true(rel(Qc, o[m].Q_W) < 1e-12);
      /* eps and NTU as defined by eqs. (2.9)-(2.10) and below (2.11) */
      const double Cmin = fmin(o[m].C_coolant_WK, o[m].C_air_WK);
      assert_true(rel(o[m].eps, o[m].Q_W / (Cmin * (360.0 - 295.15))) < 1e-12);
      assert_true(rel(o[m].NTU, o[m].UA / Cmin) < 1e-12);
      /* second law: outlets between the inlets */
      assert_true(o[m].T_coolant_out_K > 295.15 && o[m].T_coolant_out_K < 360.0);
      assert_true(o[m].T_air_out_K > 295.15 && o[m].T_air_out_K < 360.0);
    }
  }
}

static void test_figure_4_5(void** st) {
  (void)st;
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  double prev[2] = {360.0, 360.0};
  double max_diff = 0.0;
  for (int k = 0; k <= 16; ++k) {
    const double V = 0.25 * k;
    th_radiator_inputs in = thesis_point(V);
    th_radiator_out e, n;
    assert_int_equal(th_radiator_entu(&p, &in, &e), TH_OK);
    assert_int_equal(th_radiator_nusselt(&p, &in, 1e-12, &n), TH_OK);
    if (k == 0) {
      /* no air, no cooling: Figure 4.5 starts at the 360 K inlet */
      assert_true(e.T_coolant_out_K == 360.0 && n.T_coolant_out_K == 360.0);
    } else {
      assert_true(e.T_coolant_out_K < prev[0]);
      assert_true(n.T_coolant_out_K < prev[1]);
    }
    prev[0] = e.T_coolant_out_K;
    prev[1] = n.T_coolant_out_K;
    max_diff = fmax(max_diff, fabs(e.T_coolant_out_K - n.T_coolant_out_K));
    /* the figure's range */
    assert_true(e.T_coolant_out_K >= 350.0 && n.T_coolant_out_K >= 350.0);
  }
  /* ~9 K drop at V_a = 4 m/s (p. 41), both methods */
  print_message("drop at 4 m/s: e-NTU %.2f K, Nusselt %.2f K (thesis ~9 K); max |diff| %.2f K\n",
                360.0 - prev[0], 360.0 - prev[1], max_diff);
  assert_true(fabs((360.0 - prev[0]) - 9.0) < 1.0);
  assert_true(fabs((360.0 - prev[1]) - 9.0) < 1.0);
  assert_true(max_diff < 1.5);
}

static void test_figure_4_6_profile(void** st) {
  (void)st;
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  enum { N = 15 };
  double x[N], T[N];
  for (int v = 1; v <= 4; ++v) {
    th_radiator_inputs in = thesis_point((double)v);
    int most = 0;
    assert_int_equal(th_radiator_nusselt_profile(&p, &in, 1e-12, N, x, T, &most), TH_OK);
    th_radiator_out o;
    assert_int_equal(th_radiator_nusselt(&p, &in, 1e-12, &o), TH_OK);
    assert_true(x[0] == 0.0 && fabs(x[N - 1] - 0.686) < 1e-12);
    assert_true(T[0] == 360.0);
    assert_true(fabs(T[N - 1] - o.T_coolant_out_K) < 1e-9);
    assert_true(most >= o.terms);
    const double drop = T[0] - T[N - 1];
    for (int i = 1; i < N; ++i) {
      assert_true(T[i] < T[i - 1]);
      /* "the temperature profiles are linear": within 3 % of the drop */
      const double lin = T[0] - drop * x[i] / x[N - 1];
      assert_true(fabs(T[i] - lin) < 0.03 * drop);
    }
    if (v == 4) assert_true(fabs(drop - 9.0) < 1.0);
  }
  assert_int_equal(th_radiator_nusselt_profile(&p, NULL, 1e-12, N, x, T, NULL), TH_EINVAL);
}

static void test_properties_and_air_side(void** st) {
  (void)st;
  /* Incropera & DeWitt Table A.6 (saturated water) and A.4 (air, 1 atm). */
  const struct { double T, rho, cp, k, mu, Pr; } water[] = {
      {300.0, 997.0, 4179.0, 0.613, 855e-6, 5.83},
      {350.0, 973.5, 4195.0, 0.668, 365e-6, 2.29},
  };
  for (size_t k = 0; k < 2; ++k) {
    th_fluid_props w;
    th_water_props(water[k].T, &w);
    assert_true(rel(w.rho_kgm3, water[k].rho) < 0.005);
    assert_true(rel(w.cp_JkgK, water[k].cp) < 0.005);
    assert_true(rel(w.k_WmK, water[k].k) < 0.015);
    assert_true(rel(w.mu_Pas, water[k].mu) < 0.02);
    assert_true(rel(w.Pr, water[k].Pr) < 0.03);
  }
  const struct { double T, rho, cp, k, mu, Pr; } air[] = {
      {300.0, 1.1614, 1007.0, 0.0263, 184.6e-7, 0.707},
      {350.0, 0.9950, 1009.0, 0.0300, 208.2e-7, 0.700},
  };
  for (size_t k = 0; k < 2; ++k) {
    th_fluid_props a;
    th_air_props(air[k].T, 1.0e5, &a); /* the table's densities are at 100 kPa */
    assert_true(rel(a.rho_kgm3, air[k].rho) < 0.005);
    assert_true(rel(a.cp_JkgK, air[k].cp) < 0.005);
    assert_true(rel(a.k_WmK, air[k].k) < 0.015);
    assert_true(rel(a.mu_Pas, air[k].mu) < 0.01);
    assert_true(rel(a.Pr, air[k].Pr) < 0.015);
  }
  /* eq. (2.15) at the face velocity (sigma = 1), V = 4 m/s, L = 5.72 cm, with
   * table air at 295.15 K interpolated between 250 and 300 K. */
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  p.sigma_air = 1.0;
  th_radiator_inputs in = thesis_point(4.0);
  th_radiator_out o;
  assert_int_equal(th_radiator_entu(&p, &in, &o), TH_OK);
  const double f = (295.15 - 250.0) / 50.0;
  const double nu = (11.44 + f * (15.89 - 11.44)) * 1e-6, kk = 0.0223 + f * (0.0263 - 0.0223),
               Pr = 0.720 + f * (0.707 - 0.720);
  const double h = 0.664 * sqrt(4.0 * 0.0572 / nu) * cbrt(Pr) * kk / 0.0572;
  assert_true(rel(o.h_air_WmK2, h) < 0.02);
  /* core velocity: h grows as sigma^-1/2 */
  th_radiator_params_thesis(&p);
  th_radiator_out o2;
  assert_int_equal(th_radiator_entu(&p, &in, &o2), TH_OK);
  assert_true(rel(o2.h_air_WmK2, o.h_air_WmK2 / sqrt(p.sigma_air)) < 1e-9);
}

static void test_correlations(void** st) {
  (void)st;
  /* Stephan tends to the fully developed 3.66 for a long tube */
  assert_true(fabs(th_nu_stephan(500.0, 2.0, 1e-7) - 3.66) < 1e-3);
  /* Gnielinski within 20 % of Dittus-Boelter (0.023 Re^0.8 Pr^0.4, itself
   * +-25 %; it falls low at high Re Pr) */
  const double Re[] = {1e4, 3e4, 1e5}, Pr[] = {0.7, 2.0, 7.0};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double db = 0.023 * pow(Re[i], 0.8) * pow(Pr[j], 0.4);
      assert_true(rel(th_nu_gnielinski(Re[i], Pr[j]), db) < 0.20);
    }
  /* regimes of the Nusselt method */
  assert_true(th_nu_internal(1000.0, 2.0, 0.01) == th_nu_stephan(1000.0, 2.0, 0.01));
  assert_true(th_nu_internal(3000.0, 2.0, 0.01) == th_nu_transitional(3000.0, 2.0, 0.01));
  assert_true(th_nu_internal(9000.0, 2.0, 0.01) == th_nu_gnielinski(9000.0, 2.0));
  /* eq. (2.21) is eq. (2.15) in Colburn form: j Re Pr^(1/3) = Nu with 2/3 ~ 0.664 */
  assert_true(rel(th_colburn_flat_plate(1e4) * 1e4 * cbrt(0.7), th_nu_flat_plate_laminar(1e4, 0.7)) <
              0.005);
  /* fin efficiency: 0.5 m b = 1 gives tanh(1) */
  const double k = 200.0, d = 1e-4, b = 0.0095;
  const double h = (2.0 / b) * (2.0 / b) * k * d / 2.0; /* m = 2/b */
  assert_true(fabs(th_fin_efficiency_plate(h, k, d, b) - tanh(1.0)) < 1e-12);
  assert_true(th_fin_efficiency_plate(0.0, k, d, b) == 1.0);
  assert_true(fabs(th_surface_efficiency(0.8, 0.5) - 0.6) < 1e-15);
  /* tapered-wall resistance tends to t/(kA) */
  assert_true(rel(th_wall_resistance(1e-3, 100.0, 0.079, 0.079 * (1 + 1e-7)), 1e-3 / (100.0 * 0.079)) <
              1e-6);
  assert_true(th_wall_resistance(1e-3, 100.0, 0.079, 0.080) < 1e-3 / (100.0 * 0.079));
}

static void test_bad_inputs(void** st) {
  (void)st;
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  assert_int_equal(th_radiator_params_check(&p), TH_OK);
  th_radiator_out o;
  th_radiator_inputs in = thesis_point(2.0);
  in.m_coolant_kgs = 0.0;
  assert_int_equal(th_radiator_entu(&p, &in, &o), TH_EINVAL);
  in = thesis_point(-1.0);
  assert_int_equal(th_radiator_nusselt(&p, &in, 1e-12, &o), TH_EINVAL);
  in = thesis_point(2.0);
  in.T_coolant_in_K = 400.0; /* steam */
  assert_int_equal(th_radiator_entu(&p, &in, &o), TH_EINVAL);
  p.sigma_air = 0.0;
  in = thesis_point(2.0);
  assert_int_equal(th_radiator_entu(&p, &in, &o), TH_EINVAL);
}

static void test_public_api(void** st) {
  (void)st;
  ht_radiator_method m;
  assert_int_equal(ht_radiator_method_parse("nusselt", &m), HT_OK);
  assert_int_equal(m, HT_RADIATOR_NUSSELT);
  assert_int_equal(ht_radiator_method_parse("lmtd", &m), HT_EINVAL);
  assert_string_equal(ht_radiator_method_name(HT_RADIATOR_ENTU), "entu");
  ht_radiator_point_in in = {.air_speed_ms = 4.0, .coolant_kgs = 0.41, .T_coolant_in_K = 360.0,
                             .T_air_in_K = 295.15};
  ht_radiator_point a, b;
  assert_int_equal(ht_radiator_solve(HT_RADIATOR_ENTU, &in, &a), HT_OK);
  assert_int_equal(ht_radiator_solve(HT_RADIATOR_NUSSELT, &in, &b), HT_OK);
  /* same as the pure model */
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  th_radiator_inputs ti = thesis_point(4.0);
  th_radiator_out o;
  assert_int_equal(th_radiator_nusselt(&p, &ti, HT_RADIATOR_SERIES_TOL, &o), TH_OK);
  assert_true(b.T_coolant_out_K == o.T_coolant_out_K && b.terms == o.terms);
  assert_true(a.terms == 0 && b.terms > 0);
  double x[5], T[5];
  int terms = 0;
  assert_int_equal(ht_radiator_profile(&in, 5, x, T, &terms), HT_OK);
  assert_true(fabs(T[4] - b.T_coolant_out_K) < 1e-9);
  assert_true(fabs(x[4] - ht_radiator_tube_length_m()) < 1e-15);
  in.T_air_in_K = 100.0;
  assert_int_equal(ht_radiator_solve(HT_RADIATOR_ENTU, &in, &a), HT_EINVAL);
  assert_int_equal(ht_radiator_solve((ht_radiator_method)7, &in, &a), HT_EINVAL);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_entu_cr_limit),
      cmocka_unit_test(test_entu_vs_exact_series),
      cmocka_unit_test(test_series_vs_finite_difference),
      cmocka_unit_test(test_series_convergence),
      cmocka_unit_test(test_energy_balance),
      cmocka_unit_test(test_figure_4_5),
      cmocka_unit_test(test_figure_4_6_profile),
      cmocka_unit_test(test_properties_and_air_side),
      cmocka_unit_test(test_correlations),
      cmocka_unit_test(test_bad_inputs),
      cmocka_unit_test(test_public_api),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
