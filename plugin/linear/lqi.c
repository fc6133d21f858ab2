/* lqi.c -- the LQI control law (hydrotherm_control.h; issue 11).
 *
 * Design (ht_lqi_create), on the scenario itself:
 *  1. Operating point: the scenario with a constant reference T_ref_offset_K
 *     and without its input schedules (disturbance windows, heat steps: the
 *     base inputs Q_in_W, v_ram_ms) under its own PID, run to rest
 *     (ht_world_run_to_rest); u0 the commands held there.
 *  2. Linear model there (ht_linearize): inputs u_fan_V, u_pump_V; outputs the
 *     bench's sensors T_engine_K, T_radiator_K, fan_rpm, pump_rpm and the
 *     hydraulic powers power_fan_W, power_pump_W.
 *  3. Zero-order-hold discretization at the controller period h:
 *     expm([[A, B], [0, 0]] h) (scaling and squaring of a Taylor series).
 *  4. LQI: the state augmented with xi, xi+ = xi + h (T_e - T_ref); the cost
 *     per sample q_e e^2 + q_i xi^2 + w_P (P_f + P_p)^2 + r |du|^2 with the
 *     power deviation linearized (a cross term x'N u), weights
 *     q_e = 1/(0.05 K)^2, q_i = 1/(1 K s)^2, w_P = 1/(100 W)^2, r = 1/(1 V)^2.
 *  5. Kalman filter (steady state, predictor-corrector) on the four sensors
 *     with measurement noise 0.05 K (both temperatures) and 2 rpm (both
 *     speeds), standard deviations; process noise per sample sqrt(h) times
 *     0.01 K/sqrt(s) on temperatures, 1 rad/s/sqrt(s) on speeds, 1e4
 *     Pa/sqrt(s) on pressures.
 *  6. Reference feedforward: the steady deviation (dx_r, du_r) per kelvin of
 *     reference (A dx + B du = 0, dT_e = 1 K, du of least norm).
 * Riccati equations (both): the discrete algebraic Riccati equation solved by
 * the structure-preserving doubling algorithm (Chu, Fan, Lin 2005), whose
 * every step is LAPACK dgesv solves; converged when the relative change of
 * the solution is below 1e-13.
 *
 * Runtime, per sample: correct the state estimate with the sensors, command
 * u = u0 + du_r r - K_x (x^ - dx_r r) - K_i xi clamped to [floor, u_max]
 * (the PID's floors), integrate the error unless that would wind a clamped
 * command further, predict the estimate to the next sample.  The heater power
 * comes from the scenario's built-in law (stepped along, its valve commands
 * discarded), so heat schedules are kept.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_control.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rig.h"
#include "hydrotherm/hydrotherm_bench.h"
#include "hydrotherm/hydrotherm_linear.h"

extern void dgesv_(const int* n, const int* nrhs, double* a, const int* lda, int* ipiv, double* b,
                   const int* ldb, int* info);

#define LQI_NY 4 /* measured: T_e, T_r, fan_rpm, pump_rpm */
#define LQI_NU 2

typedef struct lqi {
  int nx;
  double h;
  double *Ad, *Bd, *Cm, *Dm; /* nx*nx, nx*2, 4*nx, 4*2 */
  double *L;                 /* nx*4: Kalman gain */
  double *Kx, Ki[LQI_NU];    /* 2*nx, 2 */
  double *dxr, dur[LQI_NU];  /* feedforward per K of reference */
  double u0[LQI_NU], y0[LQI_NY];
  double u_lo[LQI_NU], u_hi[LQI_NU];
  double T_off, T_amp, T_per;
  ht_controller inner;       /* the scenario's built-in law: heater power */
  int inner_n;
} lqi;

/* ---- small dense linear algebra (row-major) ---- */
static void mm(int n, int k, int m, const double* A, const double* B, double* C) { /* C = A B */
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      double s = 0;
      for (int l = 0; l < k; ++l) s += A[i * k + l] * B[l * m + j];
      C[i * m + j] = s;
    }
}
static void tr(int n, int m, const double* A, double* T) { /* T = A' (A n x m) */
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) T[j * n + i] = A[i * m + j];
}
/* X = A^-1 B, A n x n, B n x m (row-major), by dgesv.  0 ok. */
static int solve(int n, int m, const double* A, const double* B, double* X) {
  double* a = malloc(sizeof(double) * (size_t)(n * n));
  double* b = malloc(sizeof(double) * (size_t)(n * m));
  int* ip = malloc(sizeof(int) * (size_t)n);
  int info = -1;
  if (a && b && ip) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) a[j * n + i] = A[i * n + j];
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) b[j * n + i] = B[i * m + j];
    dgesv_(&n, &m, a, &n, ip, b, &n, &info);
    if (info == 0)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < m; ++j) X[i * m + j] = b[j * n + i];
  }
  free(a);
  free(b);
  free(ip);
  return info;
}
static double* zeros(int n) { return calloc((size_t)(n > 0 ? n : 1), sizeof(double)); }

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
static int dare(int n, int m, const double* A, const double* B, const double* Q, const double* R,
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

/* ---- the law ---- */
static int lqi_state_size(const void* content) {
  const lqi* q = content;
  return q->nx + 1 + LQI_NU + q->inner_n;
}

static void lqi_reset(const void* content, double* x) {
  const lqi* q = content;
  memset(x, 0, sizeof(double) * (size_t)(q->nx + 1));
  x[q->nx + 1] = q->u0[0];
  x[q->nx + 2] = q->u0[1];
  if (q->inner.ops->reset) q->inner.ops->reset(q->inner.content, x + q->nx + 1 + LQI_NU);
}

static double tref(const lqi* q, double t) {
  return q->T_off + q->T_amp * sin(2.0 * 3.14159265358979323846 * t / q->T_per);
}

static int lqi_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  const lqi* q = content;
  const int n = q->nx;
  /* the built-in law: the heater power it asks for */
  ht_actuators ai = *a;
  int rc = q->inner.ops->step(q->inner.content, x + n + 1 + LQI_NU, t, s, &ai);
  if (rc < 0) return rc;
  double* xh = x;
  double* xi = x + n;
  double* up = x + n + 1;
  const double y[LQI_NY] = {s->T_engine_K - q->y0[0], s->T_radiator_K - q->y0[1],
                            s->fan_rpm - q->y0[2], s->pump_rpm - q->y0[3]};
  const double dup[LQI_NU] = {up[0] - q->u0[0], up[1] - q->u0[1]};
  double inn[LQI_NY];
  for (int r = 0; r < LQI_NY; ++r) {
    double v = y[r];
    for (int j = 0; j < n; ++j) v -= q->Cm[r * n + j] * xh[j];
    for (int k = 0; k < LQI_NU; ++k) v -= q->Dm[r * LQI_NU + k] * dup[k];
    inn[r] = v;
  }
  double xc[64];
  for (int i = 0; i < n; ++i) {
    double v = xh[i];
    for (int r = 0; r < LQI_NY; ++r) v += q->L[i * LQI_NY + r] * inn[r];
    xc[i] = v;
  }
  const double ref = tref(q, t), dr = ref - q->T_off, e = s->T_engine_K - ref;
  double u[LQI_NU];
  int clamped = 0;
  for (int k = 0; k < LQI_NU; ++k) {
    double v = q->u0[k] + q->dur[k] * dr - q->Ki[k] * xi[0];
    for (int j = 0; j < n; ++j) v -= q->Kx[k * n + j] * (xc[j] - q->dxr[j] * dr);
    const double want = v;
    if (!(v >= q->u_lo[k])) v = q->u_lo[k];
    if (v > q->u_hi[k]) v = q->u_hi[k];
    /* the integrator winds a clamped command further when -Ki e pushes past */
    if (v != want && (-q->Ki[k] * e) * (want - v) > 0) clamped = 1;
    u[k] = v;
  }
  if (!clamped) xi[0] += q->h * e;
  for (int i = 0; i < n; ++i) {
    double v = 0;
    for (int j = 0; j < n; ++j) v += q->Ad[i * n + j] * xc[j];
    for (int k = 0; k < LQI_NU; ++k) v += q->Bd[i * LQI_NU + k] * (u[k] - q->u0[k]);
    xh[i] = v;
  }
  up[0] = u[0];
  up[1] = u[1];
  *a = ai;
  a->u_fan_V = u[0];
  a->u_pump_V = u[1];
  return 0;
}

static void lqi_free(void* content) {
  lqi* q = content;
  if (!q) return;
  free(q->Ad); free(q->Bd); free(q->Cm); free(q->Dm); free(q->L); free(q->Kx); free(q->dxr);
  ht_controller_free(&q->inner);
  free(q);
}

static const ht_controller_ops k_lqi_ops = {"lqi", lqi_state_size, lqi_reset, lqi_step, NULL, NULL, lqi_free};

static int design(lqi* q, const ht_linear* L, char* err, size_t errlen) {
  const int n = L->nx, m = LQI_NU, nz = n + 1;
  int rc = HT_ENOMEM;
  const int N2 = n + m;
  double *M = zeros(N2 * N2), *E = zeros(N2 * N2), *Az = zeros(nz * nz), *Bz = zeros(nz * m);
  double *Q = zeros(nz * nz), *Nc = zeros(nz * m), *R = zeros(m * m), *X = zeros(nz * nz);
  double *Abar = zeros(nz * nz), *Qbar = zeros(nz * nz), *RiNt = zeros(m * nz), *T = zeros(nz * nz);
  double *BtX = zeros(m * nz), *S = zeros(m * m), *Rhs = zeros(m * nz), *K = zeros(m * nz);
  double *W = zeros(n * n), *V = zeros(LQI_NY * LQI_NY), *Pf = zeros(n * n), *At = zeros(n * n);
  double *Ct = zeros(n * LQI_NY), *CP = zeros(LQI_NY * n), *Sy = zeros(LQI_NY * LQI_NY), *Lt = zeros(LQI_NY * n);
  double *Ab = zeros(n * m), *dx = zeros(n);
  if (!M || !E || !Az || !Bz || !Q || !Nc || !R || !X || !Abar || !Qbar || !RiNt || !T || !BtX ||
      !S || !Rhs || !K || !W || !V || !Pf || !At || !Ct || !CP || !Sy || !Lt || !Ab || !dx)
    goto out;
  q->nx = n;
  q->Ad = zeros(n * n); q->Bd = zeros(n * m); q->Cm = zeros(LQI_NY * n); q->Dm = zeros(LQI_NY * m);
  q->L = zeros(n * LQI_NY); q->Kx = zeros(m * n); q->dxr = zeros(n);
  if (!q->Ad || !q->Bd || !q->Cm || !q->Dm || !q->L || !q->Kx || !q->dxr) goto out;
  rc = HT_ESOLVER;
  /* ZOH discretization */
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) M[i * N2 + j] = L->A[i * n + j] * q->h;
    for (int k = 0; k < m; ++k) M[i * N2 + n + k] = L->B[i * m + k] * q->h;
  }
  if (expm(N2, M, E)) goto out;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) q->Ad[i * n + j] = E[i * N2 + j];
    for (int k = 0; k < m; ++k) q->Bd[i * m + k] = E[i * N2 + n + k];
  }
  for (int r = 0; r < LQI_NY; ++r) {
    for (int j = 0; j < n; ++j) q->Cm[r * n + j] = L->C[r * n + j];
    for (int k = 0; k < m; ++k) q->Dm[r * m + k] = L->D[r * m + k];
  }
  /* augmented model */
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) Az[i * nz + j] = q->Ad[i * n + j];
    for (int k = 0; k < m; ++k) Bz[i * m + k] = q->Bd[i * m + k];
  }
  for (int j = 0; j < n; ++j) Az[n * nz + j] = q->h * L->C[0 * n + j];
  Az[n * nz + n] = 1.0;
  for (int k = 0; k < m; ++k) Bz[n * m + k] = q->h * L->D[0 * m + k];
  /* weights */
  const double qe = 1.0 / (0.05 * 0.05), qi = 1.0, wP = 1.0 / (100.0 * 100.0), r0 = 1.0;
  double cP[64] = {0}, dP[LQI_NU];
  for (int j = 0; j < n; ++j) cP[j] = L->C[4 * n + j] + L->C[5 * n + j];
  for (int k = 0; k < m; ++k) dP[k] = L->D[4 * m + k] + L->D[5 * m + k];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) Q[i * nz + j] = qe * L->C[i] * L->C[j] + wP * cP[i] * cP[j];
  Q[n * nz + n] = qi;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < m; ++k) Nc[i * m + k] = wP * cP[i] * dP[k];
  for (int k = 0; k < m; ++k)
    for (int l = 0; l < m; ++l) R[k * m + l] = (k == l ? r0 : 0.0) + wP * dP[k] * dP[l];
  /* cross term: Abar = Az - Bz R^-1 N', Qbar = Q - N R^-1 N' */
  double Nt[LQI_NU * 64];
  tr(nz, m, Nc, Nt);
  if (solve(m, nz, R, Nt, RiNt)) goto out;
  mm(nz, m, nz, Bz, RiNt, T);
  for (int i = 0; i < nz * nz; ++i) Abar[i] = Az[i] - T[i];
  mm(nz, m, nz, Nc, RiNt, T);
  for (int i = 0; i < nz * nz; ++i) Qbar[i] = Q[i] - T[i];
  if (dare(nz, m, Abar, Bz, Qbar, R, X)) {
    ht_format_error(err, errlen, "lqi: the control Riccati equation did not converge");
    goto out;
  }
  /* K = (R + Bz' X Bz)^-1 (Bz' X Az + N') */
  double Bzt[LQI_NU * 64];
  tr(nz, m, Bz, Bzt);
  mm(m, nz, nz, Bzt, X, BtX);
  mm(m, nz, m, BtX, Bz, S);
  for (int i = 0; i < m * m; ++i) S[i] += R[i];
  mm(m, nz, nz, BtX, Az, Rhs);
  for (int i = 0; i < m * nz; ++i) Rhs[i] += Nt[i];
  if (solve(m, nz, S, Rhs, K)) goto out;
  for (int k = 0; k < m; ++k) {
    for (int j = 0; j < n; ++j) q->Kx[k * n + j] = K[k * nz + j];
    q->Ki[k] = K[k * nz + n];
  }
  /* Kalman filter: DARE on (Ad', Cm', W, V) */
  for (int i = 0; i < n; ++i) {
    const char* u = L->state_units[i];
    const double sg = !strcmp(u, "K") ? 0.01 : !strcmp(u, "rad/s") ? 1.0 : !strcmp(u, "Pa") ? 1e4 : 1e-3;
    W[i * n + i] = sg * sg * q->h;
  }
  const double sv[LQI_NY] = {0.05, 0.05, 2.0, 2.0};
  for (int r = 0; r < LQI_NY; ++r) V[r * LQI_NY + r] = sv[r] * sv[r];
  tr(n, n, q->Ad, At);
  tr(LQI_NY, n, q->Cm, Ct);
  if (dare(n, LQI_NY, At, Ct, W, V, Pf)) {
    ht_format_error(err, errlen, "lqi: the Kalman filter's Riccati equation did not converge");
    goto out;
  }
  /* L = Pf C' (C Pf C' + V)^-1, i.e. L' = Sy^-1 (C Pf) */
  mm(LQI_NY, n, n, q->Cm, Pf, CP);
  mm(LQI_NY, n, LQI_NY, CP, Ct, Sy);
  for (int i = 0; i < LQI_NY * LQI_NY; ++i) Sy[i] += V[i];
  if (solve(LQI_NY, n, Sy, CP, Lt)) goto out;
  tr(LQI_NY, n, Lt, q->L);
  /* feedforward: Ab = A^-1 B; T_e gain g = -C0 Ab - ... (static) */
  if (solve(n, m, L->A, L->B, Ab)) goto out;
  double g[LQI_NU];
  for (int k = 0; k < m; ++k) {
    double v = L->D[0 * m + k];
    for (int j = 0; j < n; ++j) v -= L->C[j] * Ab[j * m + k];
    g[k] = v; /* K of T_e per V at steady state */
  }
  const double gg = g[0] * g[0] + g[1] * g[1];
  if (!(gg > 0)) goto out;
  for (int k = 0; k < m; ++k) q->dur[k] = g[k] / gg;
  for (int j = 0; j < n; ++j) q->dxr[j] = -(Ab[j * m + 0] * q->dur[0] + Ab[j * m + 1] * q->dur[1]);
  rc = HT_OK;
out:
  free(M); free(E); free(Az); free(Bz); free(Q); free(Nc); free(R); free(X); free(Abar); free(Qbar);
  free(RiNt); free(T); free(BtX); free(S); free(Rhs); free(K); free(W); free(V); free(Pf); free(At);
  free(Ct); free(CP); free(Sy); free(Lt); free(Ab); free(dx);
  if (rc == HT_ESOLVER && err && !err[0]) ht_format_error(err, errlen, "lqi: a linear solve failed in the design");
  return rc;
}

int ht_lqi_create(const ht_config* c, ht_controller* out, char* err, size_t errlen) {
  if (!c || !out) return HT_EINVAL;
  if (err && errlen) err[0] = '\0';
  double v;
  if (ht_config_get(c, "valve", &v) == HT_OK && v > 0.5) {
    ht_format_error(err, errlen, "controller = lqi: servo valves only (valve = servo); the poppet drive is not done yet");
    return HT_EINVAL;
  }
  if (ht_config_get(c, "control", &v) == HT_OK && v > 0.5) {
    ht_format_error(err, errlen, "controller = lqi is a closed-loop law: it needs control = pid, not control = %g", v);
    return HT_EINVAL;
  }
  lqi* q = calloc(1, sizeof *q);
  if (!q) return HT_ENOMEM;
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
  int rc = ht_bench_controller_create(c, &q->inner);
  if (rc != HT_OK) {
    free(q);
    return rc;
  }
  q->inner_n = q->inner.ops->state_size ? q->inner.ops->state_size(q->inner.content) : 0;
  /* the operating point: the scenario at a constant reference under its PID, at rest */
  ht_config* c2 = ht_config_clone(c);
  ht_world* w = ht_world_create();
  char e2[256];
  rc = (c2 && w) ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_config_set(c2, "T_ref_amplitude_K", 0.0, e2, sizeof e2);
  if (rc == HT_OK) rc = ht_config_set(c2, "control", 0.0, e2, sizeof e2);
  /* the base point: without the disturbance windows and heat steps */
  if (rc == HT_OK)
    for (int i = 0; i < HT_NINPUTS; ++i) c2->sched[i].n = 0;
  if (rc == HT_OK) rc = ht_bench_build(w, c2, NULL);
  if (rc == HT_OK) rc = ht_world_init(w, NULL);
  double t_rest = 0;
  if (rc == HT_OK) {
    rc = ht_world_run_to_rest(w, 50000.0, &t_rest);
    if (rc != HT_OK)
      ht_format_error(err, errlen, "controller = lqi: no operating point: the plant under its PID at T_ref = %g K is not at rest by %g s",
                      q->T_off, t_rest);
  }
  ht_linear L = {0};
  static const char* const ins[] = {"u_fan_V", "u_pump_V"};
  static const char* const outs[] = {"T_engine_K", "T_radiator_K", "fan_rpm", "pump_rpm", "power_fan_W", "power_pump_W"};
  if (rc == HT_OK) rc = ht_linearize(w, ins, 2, outs, 6, &L, err, errlen);
  if (rc == HT_OK && L.nx > 60) rc = HT_EINVAL;
  if (rc == HT_OK) {
    for (int k = 0; k < LQI_NU; ++k) q->u0[k] = L.u0[k];
    for (int r = 0; r < LQI_NY; ++r) q->y0[r] = L.y0[r];
    rc = design(q, &L, err, errlen);
  }
  ht_linear_free(&L);
  ht_world_free(&w);
  ht_config_free(&c2);
  if (rc != HT_OK) {
    if (err && !err[0]) ht_format_error(err, errlen, "controller = lqi: design failed (%s)", ht_code_name(rc));
    lqi_free(q);
    return rc;
  }
  out->content = q;
  out->ops = &k_lqi_ops;
  return HT_OK;
}

int ht_scenario_controller_create(const ht_config* c, ht_controller* out, char* err, size_t errlen) {
  double v = 0;
  if (c && ht_config_get(c, "controller", &v) == HT_OK && v > 0.5) return ht_lqi_create(c, out, err, errlen);
  const int rc = ht_bench_controller_create(c, out);
  if (rc) ht_format_error(err, errlen, "the scenario's controller parameters make no control law");
  return rc;
}
