/* lq.c -- the pieces the linear-quadratic laws share (lq.h): the linear model
 * of the scenario's plant, its discretization, the Kalman estimator, the
 * integral augmentation, the stage cost, the Riccati solution and the LQ gain.
 *
 * The model (ht_lq_model_build), on the scenario itself:
 *  1. Operating point: the scenario with a constant reference T_ref_offset_K
 *     and without its input schedules (disturbance windows, heat steps: the
 *     base inputs Q_in_W, v_ram_ms) under its own PID, run to rest
 *     (ht_world_run_to_rest); u0 the commands held there.
 *  2. Linear model there (ht_linearize): inputs u_fan_V, u_pump_V, Q_in_W;
 *     outputs the bench's sensors T_engine_K, T_radiator_K, fan_rpm, pump_rpm
 *     and the hydraulic powers power_fan_W, power_pump_W.
 *  3. Zero-order-hold discretization at a step h: expm([[A, B], [0, 0]] h)
 *     (scaling and squaring of a Taylor series); the heater column separately.
 *  4. Kalman filter (steady state, predictor-corrector) on the four sensors
 *     with measurement noise 0.05 K (both temperatures) and 2 rpm (both
 *     speeds), standard deviations; process noise per sample sqrt(h) times
 *     0.01 K/sqrt(s) on temperatures, 1 rad/s/sqrt(s) on speeds, 1e4
 *     Pa/sqrt(s) on pressures.
 *  5. Reference feedforward: the steady deviation (dx_r, du_r) per kelvin of
 *     reference (A dx + B du = 0, dT_e = 1 K, du of least norm).
 * The stage cost per step, on the augmented state z = [x; xi; xp] (xi the
 * integral of T_e - T_ref, K s; xp the integral of the pump speed's
 * deviation from its design speed, rpm s, ht_lq_ni):
 *   ((T_e - T_ref)/w_e)^2 + (xi/w_i)^2 + ((P_f + P_p)/w_P)^2 + |(u - du_r r)/w_u|^2
 *   + (xp/w_pump)^2
 * with the power deviation linearized (P = cP x + dP u) and du_r r the steady
 * command shift a reference r needs (step 5; the LQI adds it as feedforward,
 * the MPC sees it over its preview); w_e = 0.05 K,
 * w_i = 1 K s, w_P = 100 W, w_u = 0.3 V by default (keys lq_weight_*).
 * Thermocouple lag (tau_thermocouple_s > 0): the plant's sensed temperatures
 * are states of the linearization (T_*_sensed_K); the sensors' rows of the
 * estimator and the integral's row read them (model rows 6, 7), the
 * tracking cost the true T_e; the averaged poppet model adds the two first
 * order states itself.  The estimator's prediction takes the heater power of
 * the law's Q_in schedule as a known input (m->qs).
 * Gain scheduling (lq_schedule; ht_lq_sched_*): the grid of the scenario's
 * heater powers x ram-air speeds, one model per point made as above with the
 * point's inputs as the base inputs (ht_lq_sched_config), the point at t read
 * off the scenario's schedules (lqi.c, mpc.c blend or switch).
 * Riccati equations: the discrete algebraic Riccati equation solved by the
 * structure-preserving doubling algorithm (Chu, Fan, Lin 2005), whose every
 * step is LAPACK dgesv solves; converged when the relative change of the
 * solution is below 1e-13.
 */
#define _POSIX_C_SOURCE 200809L
#include "lq.h"

#include <lapacke.h> /* LAPACK through its C interface (liblapacke) */

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "drive.h"
#include "rig.h"
#include "hydrotherm/hydrotherm_rig.h"
#include "hydrotherm/hydrotherm_linear.h"


/* ---- small dense linear algebra (row-major) ---- */
void ht_lq_mm(int n, int k, int m, const double* A, const double* B, double* C) { /* C = A B */
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      double s = 0;
      for (int l = 0; l < k; ++l) s += A[i * k + l] * B[l * m + j];
      C[i * m + j] = s;
    }
}
void ht_lq_tr(int n, int m, const double* A, double* T) { /* T = A' (A n x m) */
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) T[j * n + i] = A[i * m + j];
}
int ht_lq_solve(int n, int m, const double* A, const double* B, double* X) {
  double* a = malloc(sizeof(double) * (size_t)(n * n));
  double* b = malloc(sizeof(double) * (size_t)(n * m));
  int* ip = malloc(sizeof(int) * (size_t)n);
  int info = -1;
  if (a && b && ip) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) a[j * n + i] = A[i * n + j];
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) b[j * n + i] = B[i * m + j];
    info = LAPACKE_dgesv_work(LAPACK_COL_MAJOR, n, m, a, n, ip, b, n);
    if (info == 0)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < m; ++j) X[i * m + j] = b[j * n + i];
  }
  free(a);
  free(b);
  free(ip);
  return info;
}
double* ht_lq_zeros(int n) { return calloc((size_t)(n > 0 ? n : 1), sizeof(double)); }
#define mm ht_lq_mm
#define tr ht_lq_tr
#define solve ht_lq_solve
#define zeros ht_lq_zeros

/* expm(M), M n x n, by scaling, an 18-term Taylor series and squaring. */
static int expm(int n, const double* M, double* E) {
  double nrm = 0;
  for (int i = 0; i < n; ++i) {
    double r = 0;
    for (int j = 0; j < n; ++j) r += fabs(M[i * n + j]);
    nrm = fmax(nrm, r);
  }
  int s = 0;
  while (nrm > 0.5 && s < 60) {
    nrm *= 0.5;
    ++s;
  }
  const double sc = ldexp(1.0, -s);
  double* T = zeros(n * n);
  double* P = zeros(n * n);
  double* X = zeros(n * n);
  if (!T || !P || !X) {
    free(T); free(P); free(X);
    return -1;
  }
  for (int i = 0; i < n * n; ++i) X[i] = M[i] * sc;
  for (int i = 0; i < n; ++i) E[i * n + i] = 1.0, T[i * n + i] = 1.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (i != j) E[i * n + j] = 0.0;
  for (int k = 1; k <= 18; ++k) {
    mm(n, n, n, T, X, P);
    for (int i = 0; i < n * n; ++i) T[i] = P[i] / k, E[i] += T[i];
  }
  for (int k = 0; k < s; ++k) {
    mm(n, n, n, E, E, P);
    memcpy(E, P, sizeof(double) * (size_t)(n * n));
  }
  free(T); free(P); free(X);
  return 0;
}

/* The stabilizing solution X of the DARE
 *   X = A'XA - A'XB (R + B'XB)^-1 B'XA + Q
 * by doubling: A_k, G_k = B R^-1 B' ..., H_k -> X.  0 ok. */
int ht_lq_dare(int n, int m, const double* A, const double* B, const double* Q, const double* R,
               double* X) {
  const size_t nn = (size_t)(n * n);
  double *Ak = zeros(n * n), *G = zeros(n * n), *H = zeros(n * n), *W = zeros(n * n);
  double *Bt = zeros(m * n), *RiBt = zeros(m * n), *T1 = zeros(n * n), *T2 = zeros(n * n);
  double *T3 = zeros(n * n), *At = zeros(n * n), *Hn = zeros(n * n);
  int rc = -1;
  if (!Ak || !G || !H || !W || !Bt || !RiBt || !T1 || !T2 || !T3 || !At || !Hn) goto out;
  memcpy(Ak, A, nn * sizeof(double));
  memcpy(H, Q, nn * sizeof(double));
  tr(n, m, B, Bt);
  if (solve(m, n, R, Bt, RiBt)) goto out;
  mm(n, m, n, B, RiBt, G);
  for (int it = 0; it < 100; ++it) {
    /* W = I + G H; T1 = W^-1 A; T2 = W^-1 G */
    mm(n, n, n, G, H, W);
    for (int i = 0; i < n; ++i) W[i * n + i] += 1.0;
    if (solve(n, n, W, Ak, T1)) goto out;
    if (solve(n, n, W, G, T2)) goto out;
    tr(n, n, Ak, At);
    /* H+ = H + A' H W^-1 A */
    mm(n, n, n, H, T1, T3);
    mm(n, n, n, At, T3, Hn);
    for (size_t i = 0; i < nn; ++i) Hn[i] += H[i];
    /* G+ = G + A W^-1 G A' */
    mm(n, n, n, T2, At, T3);
    mm(n, n, n, Ak, T3, W);
    for (size_t i = 0; i < nn; ++i) G[i] += W[i];
    /* A+ = A W^-1 A */
    mm(n, n, n, Ak, T1, T3);
    memcpy(Ak, T3, nn * sizeof(double));
    double d = 0, s = 0;
    for (size_t i = 0; i < nn; ++i) {
      d = fmax(d, fabs(Hn[i] - H[i]));
      s = fmax(s, fabs(Hn[i]));
      H[i] = 0.5 * (Hn[i] + Hn[(i % (size_t)n) * (size_t)n + i / (size_t)n]); /* keep symmetric */
    }
    if (!isfinite(d)) goto out;
    if (d <= 1e-13 * s) {
      memcpy(X, H, nn * sizeof(double));
      rc = 0;
      goto out;
    }
  }
out:
  free(Ak); free(G); free(H); free(W); free(Bt); free(RiBt); free(T1); free(T2); free(T3);
  free(At); free(Hn);
  return rc;
}

/* ---- the inner law ---- */
int ht_lq_inner_before(const ht_lq_model* m, double* xin, double t, const ht_sensors* s, ht_actuators* a) {
  if (m->poppet) return 0;
  return m->inner.ops->step(m->inner.content, xin, t, s, a);
}

int ht_lq_apply(const ht_lq_model* m, double* xin, double t, const double* u, ht_actuators* a) {
  if (!m->poppet) {
    a->u_fan_V = u[0];
    a->u_pump_V = u[1];
    return 0;
  }
  a->duty_fan = u[0] / m->u_full;
  if (m->pump_duty) a->duty_pump = u[1] / m->u_full;
  return ht_controller_drive(&m->inner, xin, t, a);
}

void ht_lq_reset(const ht_lq_model* m, double* x) {
  memset(x, 0, sizeof(double) * (size_t)(m->nx + HT_LQ_NI));
  x[ht_lq_off_u(m)] = m->u0[0];
  x[ht_lq_off_u(m) + 1] = m->u0[1];
  if (m->inner.ops->reset) m->inner.ops->reset(m->inner.content, x + ht_lq_off_inner(m));
}

int ht_lq_finish(const ht_lq_model* m, double* x, const double* xc, double dxi, double dxp,
                 const double* u, double t, ht_actuators* a) {
  double xn[HT_LQ_MAXX];
  ht_lq_predict(m, xc, u, t, xn);
  return ht_lq_finish_at(m, x, xn, dxi, dxp, u, t, a);
}

int ht_lq_finish_at(const ht_lq_model* m, double* x, const double* xn, double dxi, double dxp,
                    const double* u, double t, ht_actuators* a) {
  const int n = m->nx, ou = ht_lq_off_u(m);
  x[n] += dxi;
  x[n + 1] += dxp; /* read by the points with a pump integral */
  memcpy(x, xn, sizeof(double) * (size_t)n);
  x[ou] = u[0];
  x[ou + 1] = u[1];
  return ht_lq_apply(m, x + ht_lq_off_inner(m), t, u, a);
}

int ht_lq_held(const int* at_bound, const double* push) {
  int held = 0;
  for (int k = 0; k < HT_LQ_NU; ++k)
    if ((at_bound[k] < 0 && push[k] < 0) || (at_bound[k] > 0 && push[k] > 0)) held |= 1 << k;
  return held;
}

int ht_lq_ranged(const ht_lq_model* m) {
  int r = 0;
  for (int k = 0; k < HT_LQ_NU; ++k)
    if (m->u_hi[k] > m->u_lo[k]) r |= 1 << k;
  return r;
}

/* content begins with the model (lqi, mpc): a pointer to a struct is a pointer
 * to its first member */
double ht_lq_law_next_event(const void* content, const double* x, double t) {
  const ht_lq_model* m = content;
  const double* xin = x + ht_lq_off_inner(m);
  return m->inner.ops->next_event ? m->inner.ops->next_event(m->inner.content, xin, t) : INFINITY;
}

void ht_lq_law_event(const void* content, double* x, double t, ht_actuators* a) {
  const ht_lq_model* m = content;
  if (m->inner.ops->event) m->inner.ops->event(m->inner.content, x + ht_lq_off_inner(m), t, a);
}

double ht_lq_law_reference(const void* content, const double* x, double t) {
  (void)x;
  return ht_lq_reference(content, t);
}

/* ---- the model ---- */
double ht_lq_reference(const ht_lq_model* m, double t) {
  return m->T_off + m->T_amp * sin(2.0 * 3.14159265358979323846 * t / m->T_per);
}

int ht_lq_discretize(const ht_lq_model* m, double h, double* Ad, double* Bd, double* Bqd) {
  const int n = m->nx, nu = HT_LQ_NU + 1, N2 = n + nu;
  double *M = zeros(N2 * N2), *E = zeros(N2 * N2);
  int rc = -1;
  if (!M || !E) goto out;
  /* the command columns as the LQI always had them, then the heater alone */
  for (int pass = 0; pass < 2; ++pass) {
    const int w = pass == 0 ? HT_LQ_NU : 1, N = n + w;
    memset(M, 0, sizeof(double) * (size_t)(N2 * N2));
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) M[i * N + j] = m->A[i * n + j] * h;
      for (int k = 0; k < w; ++k) M[i * N + n + k] = (pass == 0 ? m->B[i * HT_LQ_NU + k] : m->Bq[i]) * h;
    }
    if (expm(N, M, E)) goto out;
    for (int i = 0; i < n; ++i) {
      if (pass == 0) {
        for (int j = 0; j < n; ++j) Ad[i * n + j] = E[i * N + j];
        for (int k = 0; k < HT_LQ_NU; ++k) Bd[i * HT_LQ_NU + k] = E[i * N + n + k];
      } else if (Bqd) {
        Bqd[i] = E[i * N + n];
      }
    }
    if (!Bqd) break;
  }
  rc = 0;
out:
  free(M);
  free(E);
  return rc;
}

void ht_lq_augment(const ht_lq_model* m, double h, const double* Ad, const double* Bd, double* Az,
                   double* Bz) {
  const int n = m->nx, nz = ht_lq_nz(m), nu = HT_LQ_NU;
  memset(Az, 0, sizeof(double) * (size_t)(nz * nz));
  memset(Bz, 0, sizeof(double) * (size_t)(nz * nu));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) Az[i * nz + j] = Ad[i * n + j];
    for (int k = 0; k < nu; ++k) Bz[i * nu + k] = Bd[i * nu + k];
  }
  /* the law integrates the error of the sensed T_e (row 6) */
  for (int j = 0; j < n; ++j) Az[n * nz + j] = h * m->C[6 * n + j];
  Az[n * nz + n] = 1.0;
  for (int k = 0; k < nu; ++k) Bz[n * nu + k] = h * m->D[6 * nu + k];
  /* the pump's integral: xp+ = xp + h (its speed's deviation, row 3) */
  if (nz == n + 2) {
    for (int j = 0; j < n; ++j) Az[(n + 1) * nz + j] = h * m->C[3 * n + j];
    Az[(n + 1) * nz + n + 1] = 1.0;
    for (int k = 0; k < nu; ++k) Bz[(n + 1) * nu + k] = h * m->D[3 * nu + k];
  }
}

void ht_lq_stage(const ht_lq_model* m, double* Sz, double* Su, double* se) {
  const int n = m->nx, nz = ht_lq_nz(m), nu = HT_LQ_NU;
  memset(Sz, 0, sizeof(double) * (size_t)(HT_LQ_NR * nz));
  memset(Su, 0, sizeof(double) * (size_t)(HT_LQ_NR * nu));
  memset(se, 0, sizeof(double) * HT_LQ_NR);
  const double ie = 1.0 / m->w_e_K, ii = 1.0 / m->w_i_Ks, iP = 1.0 / m->w_P_W, iu = 1.0 / m->w_u_V;
  for (int j = 0; j < n; ++j) {
    Sz[0 * nz + j] = ie * m->C[0 * n + j];
    Sz[2 * nz + j] = iP * (m->C[4 * n + j] + m->C[5 * n + j]);
  }
  se[0] = ie;
  Sz[1 * nz + n] = ii;
  if (nz == n + 2) Sz[5 * nz + n + 1] = 1.0 / m->w_pump_rpms;
  for (int k = 0; k < nu; ++k) {
    Su[2 * nu + k] = iP * (m->D[4 * nu + k] + m->D[5 * nu + k]);
    Su[(3 + k) * nu + k] = iu;
    se[3 + k] = iu * m->dur[k]; /* the commands' cost is on u - du_r r */
  }
}

int ht_lq_gain(const ht_lq_model* m, const double* Az, const double* Bz, double* K, double* Xout) {
  const int nz = ht_lq_nz(m), nu = HT_LQ_NU, nr = HT_LQ_NR;
  double Sz[HT_LQ_NR * HT_LQ_MAXZ], Su[HT_LQ_NR * HT_LQ_NU], se[HT_LQ_NR];
  double Szt[HT_LQ_MAXZ * HT_LQ_NR], Sut[HT_LQ_NU * HT_LQ_NR];
  ht_lq_stage(m, Sz, Su, se);
  tr(nr, nz, Sz, Szt);
  tr(nr, nu, Su, Sut);
  double *Q = zeros(nz * nz), *Nc = zeros(nz * nu), *X = zeros(nz * nz), *Abar = zeros(nz * nz);
  double *Qbar = zeros(nz * nz), *RiNt = zeros(nu * nz), *T = zeros(nz * nz), *BtX = zeros(nu * nz);
  double *Rhs = zeros(nu * nz), *Nt = zeros(nu * nz), *Bzt = zeros(nu * nz);
  double R[HT_LQ_NU * HT_LQ_NU], S[HT_LQ_NU * HT_LQ_NU];
  int rc = -1;
  if (!Q || !Nc || !X || !Abar || !Qbar || !RiNt || !T || !BtX || !Rhs || !Nt || !Bzt) goto out;
  mm(nz, nr, nz, Szt, Sz, Q);
  mm(nz, nr, nu, Szt, Su, Nc);
  mm(nu, nr, nu, Sut, Su, R);
  /* cross term: Abar = Az - Bz R^-1 N', Qbar = Q - N R^-1 N' */
  tr(nz, nu, Nc, Nt);
  if (solve(nu, nz, R, Nt, RiNt)) goto out;
  mm(nz, nu, nz, Bz, RiNt, T);
  for (int i = 0; i < nz * nz; ++i) Abar[i] = Az[i] - T[i];
  mm(nz, nu, nz, Nc, RiNt, T);
  for (int i = 0; i < nz * nz; ++i) Qbar[i] = Q[i] - T[i];
  if (ht_lq_dare(nz, nu, Abar, Bz, Qbar, R, X)) goto out;
  /* K = (R + Bz' X Bz)^-1 (Bz' X Az + N') */
  tr(nz, nu, Bz, Bzt);
  mm(nu, nz, nz, Bzt, X, BtX);
  mm(nu, nz, nu, BtX, Bz, S);
  for (int i = 0; i < nu * nu; ++i) S[i] += R[i];
  mm(nu, nz, nz, BtX, Az, Rhs);
  for (int i = 0; i < nu * nz; ++i) Rhs[i] += Nt[i];
  if (solve(nu, nz, S, Rhs, K)) goto out;
  if (Xout) memcpy(Xout, X, sizeof(double) * (size_t)(nz * nz));
  rc = 0;
out:
  free(Q); free(Nc); free(X); free(Abar); free(Qbar); free(RiNt); free(T); free(BtX); free(Rhs);
  free(Nt); free(Bzt);
  return rc;
}

void ht_lq_correct(const ht_lq_model* m, const double* xh, const double* u_prev, const ht_sensors* s,
                   double* xc) {
  const int n = m->nx;
  const double y[HT_LQ_NY] = {s->T_engine_K - m->y0[0], s->T_radiator_K - m->y0[1],
                              s->fan_rpm - m->y0[2], s->pump_rpm - m->y0[3]};
  const double dup[HT_LQ_NU] = {u_prev[0] - m->u0[0], u_prev[1] - m->u0[1]};
  double inn[HT_LQ_NY];
  for (int r = 0; r < HT_LQ_NY; ++r) {
    double v = y[r];
    for (int j = 0; j < n; ++j) v -= m->Cm[r * n + j] * xh[j];
    for (int k = 0; k < HT_LQ_NU; ++k) v -= m->Dm[r * HT_LQ_NU + k] * dup[k];
    inn[r] = v;
  }
  for (int i = 0; i < n; ++i) {
    double v = xh[i];
    for (int r = 0; r < HT_LQ_NY; ++r) v += m->L[i * HT_LQ_NY + r] * inn[r];
    xc[i] = v;
  }
}

void ht_lq_predict(const ht_lq_model* m, const double* xc, const double* u, double t, double* xh) {
  const int n = m->nx;
  const double dq = m->qs ? ht_schedule_value(m->qs, t, m->Q_base) - m->Q0_W : 0.0;
  for (int i = 0; i < n; ++i) {
    double v = dq != 0.0 ? m->Bqd[i] * dq : 0.0;
    for (int j = 0; j < n; ++j) v += m->Ad[i * n + j] * xc[j];
    for (int k = 0; k < HT_LQ_NU; ++k) v += m->Bd[i * HT_LQ_NU + k] * (u[k] - m->u0[k]);
    xh[i] = v;
  }
}

void ht_lq_model_free(ht_lq_model* m) {
  if (!m) return;
  free(m->A); free(m->B); free(m->Bq); free(m->C); free(m->D); free(m->x0); free(m->Ad); free(m->Bd);
  free(m->Cm); free(m->Dm); free(m->L); free(m->dxr); free(m->Bqd);
  ht_controller_free(&m->inner);
  memset(m, 0, sizeof *m);
}

/* Kalman gain, reference feedforward: the model's design from its matrices. */
static int design(ht_lq_model* q, const char* const* units, const char* const* names, char* err, size_t errlen,
                  const char* who) {
  const int n = q->nx, m = HT_LQ_NU, ny = HT_LQ_NY;
  int rc = HT_ESOLVER;
  double *W = zeros(n * n), *V = zeros(ny * ny), *Pf = zeros(n * n), *At = zeros(n * n);
  double *Ct = zeros(n * ny), *CP = zeros(ny * n), *Sy = zeros(ny * ny), *Lt = zeros(ny * n);
  double *Ab = zeros(n * m);
  if (!W || !V || !Pf || !At || !Ct || !CP || !Sy || !Lt || !Ab) {
    rc = HT_ENOMEM;
    goto out;
  }
  if (ht_lq_discretize(q, q->h, q->Ad, q->Bd, q->Bqd)) goto out;
  /* the sensors: the sensed temperatures (rows 6, 7: the thermocouples'
   * states when they lag), the speeds (rows 2, 3) */
  static const int rows[HT_LQ_NY] = {6, 7, 2, 3};
  for (int r = 0; r < ny; ++r) {
    for (int j = 0; j < n; ++j) q->Cm[r * n + j] = q->C[rows[r] * n + j];
    for (int k = 0; k < m; ++k) q->Dm[r * m + k] = q->D[rows[r] * m + k];
  }
  /* Kalman filter: DARE on (Ad', Cm', W, V) */
  for (int i = 0; i < n; ++i) {
    const char* u = units[i];
    /* a thermocouple's state is its exact filter of the node's temperature:
     * (almost) no process noise of its own, so the filter explains the
     * sensors by the node temperatures */
    const int tc = names && !strncmp(names[i], "sensed ", 7);
    const double sg = tc ? 1e-5 : !strcmp(u, "K") ? 0.01 : !strcmp(u, "rad/s") ? 1.0 : !strcmp(u, "Pa") ? 1e4 : 1e-3;
    W[i * n + i] = sg * sg * q->h;
  }
  const double sv[HT_LQ_NY] = {0.05, 0.05, 2.0, 2.0};
  for (int r = 0; r < ny; ++r) V[r * ny + r] = sv[r] * sv[r];
  tr(n, n, q->Ad, At);
  tr(ny, n, q->Cm, Ct);
  if (ht_lq_dare(n, ny, At, Ct, W, V, Pf)) {
    ht_format_error(err, errlen, "%s: the Kalman filter's Riccati equation did not converge", who);
    goto out;
  }
  /* L = Pf C' (C Pf C' + V)^-1, i.e. L' = Sy^-1 (C Pf) */
  mm(ny, n, n, q->Cm, Pf, CP);
  mm(ny, n, ny, CP, Ct, Sy);
  for (int i = 0; i < ny * ny; ++i) Sy[i] += V[i];
  if (solve(ny, n, Sy, CP, Lt)) goto out;
  tr(ny, n, Lt, q->L);
  /* feedforward: Ab = A^-1 B; the steady T_e gain per volt */
  if (solve(n, m, q->A, q->B, Ab)) goto out;
  double g[HT_LQ_NU];
  for (int k = 0; k < m; ++k) {
    double v = q->D[0 * m + k];
    for (int j = 0; j < n; ++j) v -= q->C[j] * Ab[j * m + k];
    g[k] = v; /* K of T_e per V at steady state */
  }
  const double gg = g[0] * g[0] + g[1] * g[1];
  if (!(gg > 0)) {
    ht_format_error(err, errlen, "%s: at the operating point (T_e %.3f K, commands %.3g and %.3g) the commands have "
                    "no steady gain on the engine temperature: no design there", who, q->y0[0], q->u0[0], q->u0[1]);
    rc = HT_LQ_ENOGAIN;
    goto out;
  }
  for (int k = 0; k < m; ++k) q->dur[k] = g[k] / gg;
  /* the pump integral needs the steady gains on T_e and on the pump speed
   * (row 3) independent: |det| against the product of the rows' norms */
  {
    double gp[HT_LQ_NU];
    for (int k = 0; k < m; ++k) {
      double v = q->D[3 * m + k];
      for (int j = 0; j < n; ++j) v -= q->C[3 * n + j] * Ab[j * m + k];
      gp[k] = v;
    }
    const double det = g[0] * gp[1] - g[1] * gp[0];
    q->pump_int_off = !(fabs(det) > 1e-6 * sqrt(gg * (gp[0] * gp[0] + gp[1] * gp[1])));
  }
  for (int j = 0; j < n; ++j) q->dxr[j] = -(Ab[j * m + 0] * q->dur[0] + Ab[j * m + 1] * q->dur[1]);
  rc = HT_OK;
out:
  free(W); free(V); free(Pf); free(At); free(Ct); free(CP); free(Sy); free(Lt); free(Ab);
  if (rc == HT_ESOLVER && err && !err[0]) ht_format_error(err, errlen, "%s: a linear solve failed in the design", who);
  return rc;
}

static double key_or(const ht_config* c, const char* k, double def) {
  double v;
  return ht_config_get(c, k, &v) == HT_OK ? v : def;
}

/* Averages of signals over [t_from, end] of a run. */
typedef struct avg_acc {
  const ht_design_options* o;
  int stopped;
  double t_from;
  int n;
  const char* const* names;
  int idx[6];  /* the names' signals, resolved once */
  double sum[6];
  long count;
} avg_acc;
static int avg_cb(ht_world* w, void* user) {
  avg_acc* a = user;
  if (ht_lq_stopped(a->o)) return a->stopped = 1;
  if (ht_world_time(w) < a->t_from) return 0;
  for (int i = 0; i < a->n; ++i) a->sum[i] += a->idx[i] >= 0 ? ht_world_signal(w, a->idx[i]) : 0.0;
  a->count++;
  return 0;
}

/* A run of c2 (built here) for t_end with averages of names over the last
 * t_avg; the world is kept in *wout when wout is given. */
static int averaged_run(const ht_config* c2, const ht_design_options* o, double t_end, double t_avg,
                        const char* const* names, int n, double* mean, ht_world** wout) {
  ht_world* w = ht_world_create();
  if (!w) return HT_ENOMEM;
  avg_acc a = {o, 0, t_end - t_avg, n, names, {0}, {0}, 0};
  int rc = ht_bench_build(w, c2, NULL);
  if (rc == HT_OK) rc = ht_world_init(w, NULL);
  for (int i = 0; i < n; ++i) a.idx[i] = ht_world_signal_index(w, names[i]);
  if (rc == HT_OK) rc = ht_world_run(w, t_end, avg_cb, &a);
  if (rc == HT_OK && a.stopped) rc = HT_ESTATE;
  if (rc == HT_OK && a.count == 0) rc = HT_ESOLVER;
  for (int i = 0; rc == HT_OK && i < n; ++i) mean[i] = a.sum[i] / (double)a.count;
  if (rc == HT_OK && wout)
    *wout = w;
  else
    ht_world_free(&w);
  return rc;
}

/* Steps w (controller samples) until signal `name` crosses `mean` or has
 * reached it, for at most `span` seconds; HT_OK also when it never does
 * (then w is where it stopped). */
static int step_to_mean(ht_world* w, const ht_design_options* o, const char* name, double mean,
                        double span) {
  const int i = ht_world_signal_index(w, name);
  if (i < 0) return HT_OK;
  const double t_stop = ht_world_time(w) + span;
  double prev = ht_world_signal(w, i) - mean;
  while (prev != 0.0 && ht_world_time(w) < t_stop) {
    if (ht_lq_stopped(o)) return HT_ESTATE;
    const int rc = ht_world_step(w);
    if (rc != HT_OK) return rc;
    const double now = ht_world_signal(w, i) - mean;
    if ((now <= 0.0) != (prev <= 0.0)) break; /* crossed */
    prev = now;
  }
  return HT_OK;
}

/* The steady gains of one poppet duty about d0 from two open-loop runs of c3
 * (control = open loop) at d0 -+ 0.05 (40 s, averaged over the last 20):
 * key set to the duty times scale, kw the speed (signal) and kP the hydraulic
 * power per "V" (duty times u_full).  The upper duty gives pulses the valves
 * pass (pwm_min_pulse_s) even when d0 is 0 (a valve held shut, e.g. the fan
 * under ram air).  Returns the duties run in *da, *db. */
static int duty_gains(const ht_config* c, ht_config* c3, const ht_design_options* o, double u_full,
                      double d0, const char* key, double scale, const char* signal, double* kw,
                      double* kP) {
  double da = fmax(0.0, d0 - 0.05), db = fmin(1.0, d0 + 0.05), oa[2] = {0}, ob[2] = {0};
  const double dmin = key_or(c, "pwm_min_pulse_s", 0.0) * key_or(c, "pwm_freq_Hz", 1.0);
  if (db <= dmin) db = fmin(1.0, dmin + 0.05);
  const char* const fn[] = {signal, "power_W"};
  char e2[256];
  int rc = ht_config_set(c3, key, da * scale, e2, sizeof e2);
  if (rc == HT_OK) rc = averaged_run(c3, o, 40.0, 20.0, fn, 2, oa, NULL);
  if (rc == HT_OK) rc = ht_config_set(c3, key, db * scale, e2, sizeof e2);
  if (rc == HT_OK) rc = averaged_run(c3, o, 40.0, 20.0, fn, 2, ob, NULL);
  *kw = (ob[0] - oa[0]) / ((db - da) * u_full); /* rad/s per "V" */
  *kP = (ob[1] - oa[1]) / ((db - da) * u_full); /* W per "V" */
  return rc;
}

/* Poppet valves (PWM): the fan averaged over the pulses.  The model's states
 * are the fan speed (averaged: first order to its steady speed at the duty,
 * time constant the larger of one PWM period and the rotor's own), the
 * engine and radiator temperatures (their rows and the fan column of the
 * plant's own linearization after the operating run, where the fan turns at
 * its mean speed); the fan's
 * steady speed and the hydraulic power per duty from two open-loop runs at
 * duties d0 -+ 0.05 (static: the power as a D term).  The command is the
 * fan's duty times u_full_V; the pump's valves stay as duty_pump holds them,
 * or with lq_poppet_pump the pump's duty times u_full_V is the second command
 * (floor lq_poppet_pump_min), its averaged speed a last state made as the
 * fan's (steady gains about duty_pump, the fan at d0; the temperatures' pump
 * column from the same linearization). */
static int build_poppet(const ht_config* c, const char* who, const ht_design_options* o, ht_lq_model* q,
                        char* err, size_t errlen) {
  ht_config* c2 = ht_config_clone(c);
  char e2[256];
  int rc = c2 ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_config_set(c2, "T_ref_amplitude_K", 0.0, e2, sizeof e2);
  if (rc == HT_OK) rc = ht_config_set(c2, "control", 0.0, e2, sizeof e2);
  if (rc == HT_OK) rc = ht_config_set(c2, "controller", 0.0, e2, sizeof e2);
  if (rc == HT_OK)
    for (int i = 0; i < HT_NINPUTS; ++i) c2->sched[i].n = 0;
  /* the operating point: the PID's PWM at the constant reference, averaged */
  static const char* const names[] = {"duty_fan", "fan_omega_rad_s", "pump_rpm", "T_engine_K", "T_radiator_K", "power_W"};
  double av[6] = {0};
  ht_world* w = NULL;
  if (rc == HT_OK) rc = averaged_run(c2, o, 4000.0, 500.0, names, 6, av, &w);
  if (rc == HT_ESTATE && ht_lq_stopped(o)) {
    ht_format_error(err, errlen, "controller = %s: design interrupted", who);
    ht_config_free(&c2);
    return rc;
  }
  if (rc != HT_OK) {
    ht_format_error(err, errlen, "controller = %s: no operating point: the poppet plant under its PID failed (%s)", who, ht_code_name(rc));
    ht_config_free(&c2);
    return rc;
  }
  /* linearize where the fan turns at its mean speed: between pulses a fan on a
   * short duty coasts to a stop, and a standing fan moves no air, so the end
   * of the run can fall where the plant's fan column is zero (Test 14 on the
   * bench set: 0 rad/s at t = 4000 s, mean 38 rad/s, no steady gain, no
   * design).  A pulsing fan passes its mean twice a period; near the shortest
   * pulse (pwm_min_pulse_s) the PID's duty skips periods, so up to 20 */
  if (rc == HT_OK) rc = step_to_mean(w, o, "fan_omega_rad_s", av[1], 20.0 / key_or(c, "pwm_freq_Hz", 1.0));
  if (rc == HT_OK) {
    const int iw_sig = ht_world_signal_index(w, "fan_omega_rad_s");
    q->omega_fan_mean = av[1];
    q->omega_fan_lin = iw_sig >= 0 ? ht_world_signal(w, iw_sig) : 0.0;
  }
  ht_linear L = {0};
  static const char* const ins[] = {"u_fan_V", "u_pump_V", "Q_in_W"};
  static const char* const outs[] = {"T_engine_K"};
  if (rc == HT_OK) rc = ht_linearize(w, ins, 3, outs, 1, &L, err, errlen);
  const int iw = rc == HT_OK ? ht_linear_state_index(&L, "speed of rotor fan") : -1;
  const int ie = rc == HT_OK ? ht_linear_state_index(&L, "temperature of node engine") : -1;
  const int ir = rc == HT_OK ? ht_linear_state_index(&L, "temperature of node radiator") : -1;
  if (rc == HT_OK && (iw < 0 || ie < 0 || ir < 0)) {
    ht_format_error(err, errlen, "controller = %s: the poppet plant has no fan speed or node temperatures to model", who);
    rc = HT_EINVAL;
  }
  /* the fan's steady speed and the power per duty */
  const double d0 = fmin(1.0, fmax(0.0, av[0]));
  ht_config* c3 = rc == HT_OK ? ht_config_clone(c2) : NULL;
  if (rc == HT_OK && !c3) rc = HT_ENOMEM;
  if (rc == HT_OK) rc = ht_config_set(c3, "control", 1.0, e2, sizeof e2);
  if (rc == HT_OK) rc = ht_config_set(c3, "u_fan_amp_V", 0.0, e2, sizeof e2);
  double kw = 0, kP = 0;
  if (rc == HT_OK) rc = duty_gains(c, c3, o, q->u_full, d0, "u_fan0_V", q->u_full, "fan_omega_rad_s", &kw, &kP);
  if (rc == HT_OK && !(kw > 0)) {
    ht_format_error(err, errlen, "controller = %s: the fan's speed does not rise with its duty about %g", who, d0);
    rc = HT_EINVAL;
  }
  /* the pump's duty as the second command (lq_poppet_pump): its steady speed
   * and power per duty the same way about duty_pump, the fan at d0 */
  const double dp0 = fmin(1.0, fmax(0.0, key_or(c, "duty_pump", 1.0)));
  double kwp = 0, kPp = 0;
  if (rc == HT_OK && q->pump_duty) {
    rc = ht_config_set(c3, "u_fan0_V", d0 * q->u_full, e2, sizeof e2);
    if (rc == HT_OK) rc = duty_gains(c, c3, o, q->u_full, dp0, "duty_pump", 1.0, "pump_omega_rad_s", &kwp, &kPp);
    if (rc == HT_OK && !(kwp > 0)) {
      ht_format_error(err, errlen, "controller = %s: the pump's speed does not rise with its duty about %g", who, dp0);
      rc = HT_EINVAL;
    }
  }
  /* with thermocouple lag two more states: the sensed T_e, T_r (first order
   * to the node's temperature), which the sensors read */
  const double tc = key_or(c, "tau_thermocouple_s", 0.0);
  const int np = tc > 0 ? 5 : 3, n = np + (q->pump_duty != 0); /* the pump's speed last */
  const int ip = rc == HT_OK && q->pump_duty ? ht_linear_state_index(&L, "speed of rotor pump") : -1;
  if (rc == HT_OK && q->pump_duty && ip < 0) {
    ht_format_error(err, errlen, "controller = %s: the poppet plant has no pump speed to model", who);
    rc = HT_EINVAL;
  }
  if (rc == HT_OK) {
    q->nx = n;
    q->A = zeros(n * n); q->B = zeros(n * HT_LQ_NU); q->Bq = zeros(n); q->C = zeros(HT_LQ_NC * n);
    q->D = zeros(HT_LQ_NC * HT_LQ_NU); q->x0 = zeros(n); q->Ad = zeros(n * n); q->Bd = zeros(n * HT_LQ_NU);
    q->Cm = zeros(HT_LQ_NY * n); q->Dm = zeros(HT_LQ_NY * HT_LQ_NU); q->L = zeros(n * HT_LQ_NY);
    q->dxr = zeros(n); q->Bqd = zeros(n);
    if (!q->A || !q->B || !q->Bq || !q->C || !q->D || !q->Ad || !q->Bd || !q->Cm || !q->Dm || !q->L || !q->dxr || !q->x0 || !q->Bqd)
      rc = HT_ENOMEM;
  }
  if (rc == HT_OK) {
    const int nl = L.nx, id[3] = {iw, ie, ir};
    const double a_ww = L.A[iw * nl + iw];
    const double tau = fmax(1.0 / key_or(c, "pwm_freq_Hz", 1.0), a_ww < 0 ? -1.0 / a_ww : 0.0);
    q->A[0] = -1.0 / tau;
    q->B[0 * HT_LQ_NU + 0] = kw / tau;
    for (int i = 1; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) q->A[i * n + j] = L.A[id[i] * nl + id[j]];
      q->Bq[i] = L.B[id[i] * 3 + 2];
    }
    q->C[0 * n + 1] = 1.0;                           /* T_engine   */
    q->C[1 * n + 2] = 1.0;                           /* T_radiator */
    q->C[2 * n + 0] = 60.0 / (2.0 * 3.14159265358979323846); /* fan rpm    */
    if (q->pump_duty) { /* the pump's speed: first order as the fan's, read by the temperatures */
      const double a_pp = L.A[ip * nl + ip];
      const double tau_p = fmax(1.0 / key_or(c, "pwm_freq_Hz", 1.0), a_pp < 0 ? -1.0 / a_pp : 0.0);
      q->A[np * n + np] = -1.0 / tau_p;
      q->B[np * HT_LQ_NU + 1] = kwp / tau_p;
      for (int i = 1; i < 3; ++i) q->A[i * n + np] = L.A[id[i] * nl + ip];
      q->C[3 * n + np] = 60.0 / (2.0 * 3.14159265358979323846); /* pump rpm */
      q->x0[np] = av[2] * 2.0 * 3.14159265358979323846 / 60.0;
      q->D[5 * HT_LQ_NU + 1] = kPp;                /* the pump's power */
    }
    q->x0[0] = av[1];
    q->x0[1] = av[3];
    q->x0[2] = av[4];
    if (n == 5) {
      for (int i = 3; i < 5; ++i) {
        q->A[i * n + i] = -1.0 / tc;
        q->A[i * n + (i - 2)] = 1.0 / tc;
        q->x0[i] = q->x0[i - 2];
      }
      q->C[6 * n + 3] = 1.0;                         /* the sensed temperatures */
      q->C[7 * n + 4] = 1.0;
    } else {
      q->C[6 * n + 1] = 1.0;                         /* sensed: not lagged */
      q->C[7 * n + 2] = 1.0;
    }
    q->D[4 * HT_LQ_NU + 0] = kP;                     /* power (as the fan's) */
    q->u0[0] = d0 * q->u_full;
    q->u0[1] = q->pump_duty ? dp0 * q->u_full : 0.0;
    if (!q->pump_duty) q->u_lo[1] = q->u_hi[1] = 0.0; /* the pump is not the law's */
    q->Q0_W = L.u0[2];
    q->y0[0] = av[3];
    q->y0[1] = av[4];
    q->y0[2] = av[1] * 60.0 / (2.0 * 3.14159265358979323846);
    q->y0[3] = av[2];
    const char* units[6] = {"rad/s", "K", "K", "K", "K"};
    const char* snames[6] = {"fan", "engine", "radiator", "sensed engine", "sensed radiator"};
    units[np] = "rad/s";
    snames[np] = "pump";
    rc = design(q, units, snames, err, errlen, who);
  }
  if (rc == HT_ESTATE && ht_lq_stopped(o)) ht_format_error(err, errlen, "controller = %s: design interrupted", who);
  ht_linear_free(&L);
  ht_world_free(&w);
  ht_config_free(&c3);
  ht_config_free(&c2);
  return rc;
}

/* The end of ht_lq_model_build: on failure the model is freed, keeping only
 * whether the cause was no steady gain (HT_ESOLVER either way). */
static int build_failed(ht_lq_model* q, int rc, const char* who, char* err, size_t errlen) {
  if (rc == HT_OK) return rc;
  const int no_gain = rc == HT_LQ_ENOGAIN;
  if (no_gain) rc = HT_ESOLVER;
  if (err && !err[0]) ht_format_error(err, errlen, "controller = %s: design failed (%s)", who, ht_code_name(rc));
  ht_lq_model_free(q);
  q->no_gain = no_gain;
  return rc;
}

int ht_lq_stopped(const ht_design_options* o) { return o && o->stop && o->stop(o->user); }

/* the keys that choose and tune a law: a law designed on another
 * configuration keeps the run's */
static const char* const k_law_keys[] = {
    "controller",    "control",       "period_s",      "T_ref_offset_K", "T_ref_amplitude_K",
    "T_ref_period_s", "lq_weight_e_K", "lq_weight_i_Ks", "lq_weight_P_W", "lq_weight_u_V",
    "lq_schedule",   "mpc_step_s",    "mpc_horizon",   "mpc_u_fan_on_V", "mpc_preview",
    "lq_weight_pump_rpms", "mpc_preview_points", "lqi_preview_s", "lq_poppet_pump",
    "lq_poppet_pump_min"};

int ht_lq_design_config(const ht_config* c, const ht_design_options* o, ht_config** d, char* err,
                        size_t errlen) {
  *d = NULL;
  if (!o || !o->design) return HT_OK;
  double vr = 0, vd = 0;
  ht_config_get(c, "valve", &vr);
  ht_config_get(o->design, "valve", &vd);
  if (vr != vd) {
    ht_format_error(err, errlen, "the design configuration has valve = %g, the run valve = %g: a law is designed on a plant of its own valves", vd, vr);
    return HT_EINVAL;
  }
  ht_config* x = ht_config_clone(o->design);
  if (!x) return HT_ENOMEM;
  for (size_t i = 0; i < sizeof k_law_keys / sizeof k_law_keys[0]; ++i) {
    double v;
    char e2[256];
    if (ht_config_get(c, k_law_keys[i], &v) != HT_OK || ht_config_set(x, k_law_keys[i], v, e2, sizeof e2) != HT_OK) {
      ht_format_error(err, errlen, "the design configuration: %s: %s", k_law_keys[i], e2);
      ht_config_free(&x);
      return HT_EINVAL;
    }
  }
  *d = x;
  return HT_OK;
}

int ht_lq_bind_run(ht_lq_model* m, ht_lq_sched* s, const ht_config* c, char* err, size_t errlen) {
  ht_controller in = {0};
  int rc = ht_bench_controller_create(c, &in);
  if (rc != HT_OK) {
    ht_format_error(err, errlen, "the run's parameters make no built-in law");
    return rc;
  }
  const int n = in.ops->state_size ? in.ops->state_size(in.content) : 0;
  if (n != m->inner_n) {
    ht_controller_free(&in);
    ht_format_error(err, errlen, "the run's built-in law has %d states, the design's %d", n, m->inner_n);
    return HT_EINVAL;
  }
  ht_controller_free(&m->inner);
  m->inner = in;
  if (s) {
    s->qs = c->sched[HT_IN_Q_IN];
    s->vs = c->sched[HT_IN_V_RAM];
    s->Q_base = key_or(c, "Q_in_W", 0.0);
    s->v_base = key_or(c, "v_ram_ms", 0.0);
    m->Q_base = s->Q_base;
  }
  return HT_OK;
}

int ht_lq_model_build(const ht_config* c, const char* who, const ht_design_options* o, ht_lq_model* q,
                      char* err, size_t errlen) {
  memset(q, 0, sizeof *q);
  ht_controller_params p;
  ht_bench_controller_params(c, &p);
  q->h = p.period_s;
  q->T_off = p.T_ref_offset_K;
  q->T_amp = p.T_ref_amplitude_K;
  q->T_per = p.T_ref_period_s;
  const double umax = p.u_full_V > 0 ? fmin(p.u_max_V, p.u_full_V) : p.u_max_V;
  q->u_lo[0] = p.u_min_fan_V;
  q->u_lo[1] = p.u_min_pump_V;
  q->u_hi[0] = q->u_hi[1] = umax;
  /* the weights: every configuration holds every key, its default in
   * config_keys.def (one place) */
  q->w_e_K = key_or(c, "lq_weight_e_K", NAN);
  q->w_i_Ks = key_or(c, "lq_weight_i_Ks", NAN);
  q->w_P_W = key_or(c, "lq_weight_P_W", NAN);
  q->w_u_V = key_or(c, "lq_weight_u_V", NAN);
  q->w_pump_rpms = key_or(c, "lq_weight_pump_rpms", NAN);
  q->u_full = p.u_full_V > 0 ? p.u_full_V : 10.0;
  q->poppet = p.valve == HT_VALVE_POPPET;
  if (q->poppet) { /* the poppet PID's limits are duties (0..1) */
    q->u_lo[0] = 0.0;
    q->u_hi[0] = q->u_full * fmin(1.0, p.u_max_V);
    q->pump_duty = p.pwm_pump;
    q->u_lo[1] = q->u_full * key_or(c, "lq_poppet_pump_min", 0.0);
    q->u_hi[1] = q->u_hi[0];
  }
  int rc = ht_bench_controller_create(c, &q->inner);
  if (rc != HT_OK) return rc;
  q->inner_n = q->inner.ops->state_size ? q->inner.ops->state_size(q->inner.content) : 0;
  if (q->poppet) {
    rc = build_poppet(c, who, o, q, err, errlen);
    return build_failed(q, rc, who, err, errlen);
  }
  /* the operating point: the scenario at a constant reference under its PID, at rest */
  ht_config* c2 = ht_config_clone(c);
  ht_world* w = ht_world_create();
  char e2[256];
  rc = (c2 && w) ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_config_set(c2, "T_ref_amplitude_K", 0.0, e2, sizeof e2);
  if (rc == HT_OK) rc = ht_config_set(c2, "control", 0.0, e2, sizeof e2);
  if (rc == HT_OK) rc = ht_config_set(c2, "controller", 0.0, e2, sizeof e2);
  /* the base point: without the disturbance windows and heat steps */
  if (rc == HT_OK)
    for (int i = 0; i < HT_NINPUTS; ++i) c2->sched[i].n = 0;
  if (rc == HT_OK) rc = ht_bench_build(w, c2, NULL);
  if (rc == HT_OK) rc = ht_world_init(w, NULL);
  double t_rest = 0;
  if (rc == HT_OK) {
    rc = ht_world_run_to_rest_stop(w, 50000.0, o ? o->stop : NULL, o ? o->user : NULL, &t_rest);
    if (rc == HT_ESTATE && ht_lq_stopped(o))
      ht_format_error(err, errlen, "controller = %s: design interrupted at t = %g s of the run to the operating point", who, t_rest);
    else if (rc != HT_OK)
      ht_format_error(err, errlen, "controller = %s: no operating point: the plant under its PID at T_ref = %g K is not at rest by %g s",
                      who, q->T_off, t_rest);
  }
  ht_linear L = {0};
  static const char* const ins[] = {"u_fan_V", "u_pump_V", "Q_in_W"};
  /* with thermocouple lag the sensors read its states (T_*_sensed_K) */
  static const char* const outs[] = {"T_engine_K", "T_radiator_K", "fan_rpm", "pump_rpm", "power_fan_W", "power_pump_W",
                                     "T_engine_sensed_K", "T_radiator_sensed_K"};
  const int lag = key_or(c, "tau_thermocouple_s", 0.0) > 0;
  const int ny = lag ? 8 : 6;
  if (rc == HT_OK) rc = ht_linearize(w, ins, 3, outs, ny, &L, err, errlen);
  if (rc == HT_OK && L.nx > HT_LQ_MAXX) rc = HT_EINVAL;
  if (rc == HT_OK) {
    const int n = L.nx;
    q->nx = n;
    q->A = zeros(n * n); q->B = zeros(n * HT_LQ_NU); q->Bq = zeros(n); q->C = zeros(HT_LQ_NC * n);
    q->D = zeros(HT_LQ_NC * HT_LQ_NU); q->x0 = zeros(n); q->Ad = zeros(n * n); q->Bd = zeros(n * HT_LQ_NU);
    q->Cm = zeros(HT_LQ_NY * n); q->Dm = zeros(HT_LQ_NY * HT_LQ_NU); q->L = zeros(n * HT_LQ_NY);
    q->dxr = zeros(n); q->Bqd = zeros(n);
    if (!q->A || !q->B || !q->Bq || !q->C || !q->D || !q->Ad || !q->Bd || !q->Cm || !q->Dm || !q->L || !q->dxr || !q->x0 || !q->Bqd)
      rc = HT_ENOMEM;
  }
  if (rc == HT_OK) {
    const int n = L.nx;
    memcpy(q->A, L.A, sizeof(double) * (size_t)(n * n));
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < HT_LQ_NU; ++k) q->B[i * HT_LQ_NU + k] = L.B[i * 3 + k];
      q->Bq[i] = L.B[i * 3 + 2];
    }
    memcpy(q->x0, L.x0, sizeof(double) * (size_t)n);
    for (int r = 0; r < HT_LQ_NC; ++r) {
      const int src = r < ny ? r : r - 6; /* no lag: the sensed rows are T_e's, T_r's */
      for (int j = 0; j < n; ++j) q->C[r * n + j] = L.C[src * n + j];
      for (int k = 0; k < HT_LQ_NU; ++k) q->D[r * HT_LQ_NU + k] = L.D[src * 3 + k];
    }
    for (int k = 0; k < HT_LQ_NU; ++k) q->u0[k] = L.u0[k];
    q->Q0_W = L.u0[2];
    for (int r = 0; r < HT_LQ_NY; ++r) q->y0[r] = L.y0[r];
    if (lag) q->y0[0] = L.y0[6], q->y0[1] = L.y0[7];
    rc = design(q, L.state_units, (const char* const*)L.states, err, errlen, who);
  }
  ht_linear_free(&L);
  ht_world_free(&w);
  ht_config_free(&c2);
  return build_failed(q, rc, who, err, errlen);
}

/* ---- gain scheduling ---- */
int ht_lq_holds_reference(const ht_lq_model* m) { return fabs(m->y0[0] - m->T_off) <= 0.5; }

static int add_value(double* g, int* n, double v) {
  for (int i = 0; i < *n; ++i)
    if (g[i] == v) return 0;
  if (*n >= HT_LQ_MAXG) return -1;
  int i = *n;
  while (i > 0 && g[i - 1] > v) { /* keep ascending */
    g[i] = g[i - 1];
    --i;
  }
  g[i] = v;
  ++*n;
  return 0;
}

int ht_lq_sched_init(const ht_config* c, const char* who, ht_lq_sched* s, char* err, size_t errlen) {
  memset(s, 0, sizeof *s);
  s->Q_base = key_or(c, "Q_in_W", 0.0);
  s->v_base = key_or(c, "v_ram_ms", 0.0);
  s->qs = c->sched[HT_IN_Q_IN];
  s->vs = c->sched[HT_IN_V_RAM];
  s->Qg[0] = s->Q_base;
  s->vg[0] = s->v_base;
  s->nq = s->nv = 1;
  if (key_or(c, "lq_schedule", 0.0) > 0.5) {
    for (int k = 0; k < s->qs.n; ++k)
      if (add_value(s->Qg, &s->nq, s->qs.step[k].value)) {
        ht_format_error(err, errlen, "controller = %s, lq_schedule = 1: the Q_in schedule has more than %d distinct heater powers", who, HT_LQ_MAXG);
        return HT_EINVAL;
      }
    for (int k = 0; k < s->vs.n; ++k)
      if (add_value(s->vg, &s->nv, s->vs.step[k].value)) {
        ht_format_error(err, errlen, "controller = %s, lq_schedule = 1: the ram-air schedule has more than %d distinct speeds", who, HT_LQ_MAXG);
        return HT_EINVAL;
      }
  }
  int iq = 0, iv = 0;
  while (s->Qg[iq] != s->Q_base) ++iq;
  while (s->vg[iv] != s->v_base) ++iv;
  s->base = iq * s->nv + iv;
  return HT_OK;
}

int ht_lq_sched_design(const ht_config* c, const ht_lq_sched* s, const char* who, void* base,
                       void** pts, ht_lq_point_design design_at, void (*free_content)(void*),
                       char* err, size_t errlen) {
  const ht_lq_model* bm = base;
  int rc = HT_OK;
  for (int i = 0; rc == HT_OK && i < ht_lq_sched_points(s); ++i) {
    pts[i] = base;
    if (i == s->base) continue;
    if (ht_lq_stopped(s->design)) {
      ht_format_error(err, errlen, "controller = %s: design interrupted", who);
      return HT_ESTATE;
    }
    ht_config* ci = ht_lq_sched_config(c, s, i);
    if (!ci) return HT_ENOMEM;
    void* p = design_at(c, ci, base, err, errlen, &rc);
    ht_config_free(&ci);
    if (!p) return rc != HT_OK ? rc : HT_ENOMEM;
    pts[i] = p;
    const ht_lq_model* pm = p;
    if (rc == HT_ESOLVER && pm->no_gain) { /* no authority at its operating point: the base's */
      free_content(p);
      pts[i] = base;
      rc = HT_OK;
      if (err && errlen) err[0] = '\0';
    } else if (rc == HT_OK && !ht_lq_holds_reference(pm)) { /* no design point: the base's */
      free_content(p);
      pts[i] = base;
    } else if (rc == HT_OK && pm->nx != bm->nx) {
      ht_format_error(err, errlen, "%s: lq_schedule: the linear model at Q_in_W = %g, v_ram_ms = %g has %d states, at the base inputs %d",
                      who, s->Qg[i / s->nv], s->vg[i % s->nv], pm->nx, bm->nx);
      rc = HT_EINVAL;
    }
  }
  return rc;
}

ht_config* ht_lq_sched_config(const ht_config* c, const ht_lq_sched* s, int i) {
  ht_config* c2 = ht_config_clone(c);
  char e2[256];
  if (c2 && (ht_config_set(c2, "Q_in_W", s->Qg[i / s->nv], e2, sizeof e2) != HT_OK ||
             ht_config_set(c2, "v_ram_ms", s->vg[i % s->nv], e2, sizeof e2) != HT_OK))
    ht_config_free(&c2);
  return c2;
}

/* the interval of v on the grid g (n): lower index and the weight of the upper */
static void bracket(const double* g, int n, double v, int* i0, double* f) {
  *i0 = 0;
  *f = 0.0;
  if (n < 2 || !(v > g[0])) return;
  if (v >= g[n - 1]) {
    *i0 = n - 1;
    return;
  }
  int i = 0;
  while (v >= g[i + 1]) ++i;
  *i0 = i;
  *f = (v - g[i]) / (g[i + 1] - g[i]);
}

int ht_lq_sched_weights(const ht_lq_sched* s, double t, int* idx, double* w) {
  if (s->nq * s->nv == 1) {
    idx[0] = 0;
    w[0] = 1.0;
    return 1;
  }
  int iq, iv;
  double fq, fv;
  bracket(s->Qg, s->nq, ht_schedule_value(&s->qs, t, s->Q_base), &iq, &fq);
  bracket(s->vg, s->nv, ht_schedule_value(&s->vs, t, s->v_base), &iv, &fv);
  int k = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      const double wa = a ? fq : 1.0 - fq, wb = b ? fv : 1.0 - fv;
      if (!(wa * wb > 0)) continue;
      idx[k] = (iq + a) * s->nv + iv + b;
      w[k++] = wa * wb;
    }
  return k;
}

double ht_lq_sched_next_switch(const ht_lq_sched* s, double t) {
  double ts = INFINITY;
  if (ht_lq_sched_points(s) == 1) return ts;
  const ht_schedule* sc[2] = {&s->qs, &s->vs};
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < sc[i]->n; ++k)
      if (sc[i]->step[k].t_s > t && sc[i]->step[k].t_s < ts) ts = sc[i]->step[k].t_s;
  return ts;
}
