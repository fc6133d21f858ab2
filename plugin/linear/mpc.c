/* mpc.c -- the MPC control law (controller = mpc; hydrotherm_control.h).
 *
 * Model, estimator and integral: the LQI's (lq.c): the linear model of the
 * scenario's plant at its operating point, the steady Kalman filter on the
 * four sensors run every controller sample, the integral of T_e - T_ref.
 *
 * Prediction: on a grid of mpc_step_s (hp), horizon mpc_horizon steps (N):
 * the model discretized at hp (ht_lq_discretize, with the heater column) and
 * augmented with the integral (ht_lq_augment).  The command changes only on
 * that grid and is held between (the estimator still corrects and predicts
 * every period_s).  Cost: the LQI's stage cost (ht_lq_stage: tracking error,
 * integral, linearized hydraulic power, commands about their steady shift
 * for the reference) over the N steps plus the terminal cost z_N' X z_N with
 * X the Riccati solution of the same cost on the grid, so with no bound
 * active the first move is the LQ law's on that grid (tests/test_mpc.c).
 *
 * Preview (mpc_preview = on): the reference T_ref(t + k hp) and the heater
 * power of the scenario's Q_in schedule at t + k hp enter the prediction;
 * off: both held at their values now.  Ram air and ambient are not previewed
 * (the integral removes them).
 *
 * Constraints: bounds on the commands only, at every step of the horizon:
 *   pump:  u_min_pump_V <= u_pump <= u_max (u_full_V)
 *   fan:   max(u_min_fan_V, mpc_u_fan_on_V) <= u_fan <= u_max
 * The fan-off region (the fan off below mpc_u_fan_on_V, where the linear
 * model made at the running fan does not hold) is the fan's lower bound:
 * when the QP holds the fan's first move at that bound with a positive
 * multiplier (it would go lower), the fan is commanded off (u_min_fan_V).
 *
 * The QP: condensed, the predictions eliminated, the cost |M U + rho(z0,
 * preview)|^2 over the 2N command deviations U: a bounded least-squares
 * problem, solved as the QP 1/2 U'HU + g'U (H = M'M fixed at creation, g =
 * M' rho per solve) by the project's own primal active-set solver on LAPACK's
 * Cholesky (boxqp.c), warm-started from the previous solution shifted by one
 * step.  Why not a library: Debian 12 packages neither OSQP nor qpOASES;
 * Ipopt (coinor-libipopt-dev) is an interior-point NLP solver that cannot be
 * warm-started well and costs far more per solve for 100 variables with only
 * bounds; Ceres's bounded least squares is C++ with a large dependency tree.
 * With only box constraints an active-set method ends in finitely many steps
 * with the exact KKT point (checked in tests/test_mpc.c).
 *
 * Scheduled (lq_schedule = 1, lq.h): one such law per grid point; at a
 * sample the point of the largest weight corrects the estimate (kept about
 * the base point's states) in its own coordinates, solves the QP and
 * predicts.  The preview across a switch (mpc_preview and
 * mpc_preview_points on): a step of the horizon is predicted on the law of
 * the point of its own time (its grid model, steady commands, bounds and
 * stage cost; the terminal cost the point's at t + N hp), the state moved
 * into each point's deviation coordinates at its switch (x - x0_p -> x -
 * x0_q) and the commands, about the point at t's u0 over the whole
 * horizon, shifted into each step's point's (u0_0 - u0_q): both constant,
 * so they enter rho, and M and H = M'M are made for the solve (the switch
 * times from ht_lq_sched_next_switch; at most N solves per switch, the
 * others use the design's).  A point without the pump's integral holds it
 * over its steps.  mpc_preview_points = 0: the whole horizon on the point
 * at t.  At a switch the warm start is moved into the new point's command
 * coordinates; its working set is kept when the last solve's horizon had
 * crossed the switch, else cleared.
 *
 * Anti-windup (ht_lq_held): the integral stops only while every command
 * with a range sits at a bound the integral pushes it further into (the fan
 * the way its steady gain removes the error, the pump, with almost none in
 * the design, the way the LQ gain's integral term moves it); in the
 * warm-up while any command sits at a bound the LQ gain's integral term
 * pushes into, and over the first prediction step; with the pump at its
 * bound the integral goes on
 * through the fan, whose bounds the QP knows, and with the fan at its floor
 * through the pump, so a fixed reference is held on a plant the law was not
 * designed on while a valve has range.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_control.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "boxqp.h"
#include "config.h"
#include "lq.h"
#include "mpc.h"

#include <lapacke.h> /* LAPACK through its C interface (liblapacke) */

typedef struct mpc {
  ht_lq_model m;
  int N, nz, nv, nrow, preview;
  int preview_points;            /* mpc_preview_points: the steps' own points  */
  double hp;
  double *Az, *Bz, *Bqz;         /* the grid model: nz*nz, nz*2, nz           */
  double Sz[HT_LQ_NR * HT_LQ_MAXZ], Su[HT_LQ_NR * HT_LQ_NU], se[HT_LQ_NR];
  double* Rx;                    /* terminal: X = Rx' Rx (upper), nz*nz        */
  double* M;                     /* nrow x nv                                  */
  double* H;                     /* nv x nv                                    */
  double* Kp;                    /* LQ gain on the grid, 2 x nz                */
  double lo[2], hi[2];           /* bounds on the deviations                   */
  double u_off;                  /* the fan's off command                      */
  int fan_off_region;            /* the fan's QP bound is above its floor      */
  ht_schedule qs;                /* the heater schedule                        */
  double Q_base;
  ht_lq_sched sc;                /* the design points (lq_schedule)            */
  void** pt;                     /* their laws (mpc), pt[sc.base] = this; NULL: one */
} mpc;
_Static_assert(offsetof(mpc, m) == 0, "ht_lq_law_event and _next_event take the content as its model");

/* the state: [xh nx][xi][xp][u 2][inner][k, iters, active, fan_off, t, point, warm, t0, crossed, z0 nx+2][U nv][ws nv]
 * (t0: the time of the first solve; crossed: 1 when the last solve's
 * horizon crossed a switch to another point's law)
 * (z0 and U in the coordinates of the point of the last solve; warm: 0 in
 * the warm-up, 1 once the fan has sat at its floor there, 2 after it: the
 * engine has reached the reference or the fan has left its floor) */
enum { S_K, S_IT, S_ACT, S_OFF, S_T, S_P, S_W, S_T0, S_C, S_N };
static int base(const mpc* q) { return ht_lq_off_inner(&q->m) + q->m.inner_n; }

static int mpc_state_size(const void* content) {
  const mpc* q = content;
  return base(q) + S_N + q->m.nx + HT_LQ_NI + 2 * q->nv;
}

static void mpc_reset(const void* content, double* x) {
  const mpc* q = content;
  memset(x, 0, sizeof(double) * (size_t)mpc_state_size(q));
  ht_lq_reset(&q->m, x);
  x[base(q) + S_K] = -1.0;
  x[base(q) + S_P] = q->pt ? q->sc.base : 0;
}

/* The design point at t: the one of the largest weight (the schedules are
 * steps, so at any t one point has weight 1); its index in *ip. */
static const struct mpc* point_at(const mpc* q, double t, int* ip) {
  if (!q->pt) {
    *ip = 0;
    return q;
  }
  int idx[4];
  double w[4];
  const int k = ht_lq_sched_weights(&q->sc, t, idx, w);
  int best = 0;
  for (int i = 1; i < k; ++i)
    if (w[i] > w[best]) best = i;
  *ip = idx[best];
  return q->pt[idx[best]];
}
static const struct mpc* point_of(const mpc* q, double i) {
  return q->pt ? q->pt[(int)i] : q;
}

/* The design points of a solve's steps at t: pts[k] the law whose model,
 * steady commands, bounds and stage cost step k (from t + k hp) is predicted
 * with, k = 0 .. N-1, and pts[N] the terminal cost's (at t + N hp): the point
 * of each step's own time when the preview crosses a switch of the
 * schedules (mpc_preview and mpc_preview_points on), else the point at t
 * throughout.  Returns 1 when some step's law is not pts[0]'s. */
static int horizon_points(const mpc* q0, double t, const mpc** pts) {
  int ip;
  const mpc* p0 = point_at(q0, t, &ip);
  const int N = p0->N;
  for (int k = 0; k <= N; ++k) pts[k] = p0;
  if (!q0->pt || !p0->preview || !p0->preview_points || ht_lq_sched_next_switch(&q0->sc, t) > t + N * p0->hp)
    return 0;
  int crosses = 0;
  for (int k = 1; k <= N; ++k) {
    pts[k] = point_at(q0, t + k * p0->hp, &ip);
    crosses |= pts[k] != p0;
  }
  return crosses;
}

/* Deviation coordinates along the horizon (a step's state and commands
 * about its point's x0 and u0; the commands U of the QP about pts[0]'s u0
 * throughout): moving the state from point a's coordinates into b's adds
 * x0_a - x0_b (the integrals are the same in both); the commands of step k
 * about its own point are U_k + u0_0 - u0_k. */
static void move_state(const mpc* a, const mpc* b, double* z) {
  for (int j = 0; j < a->m.nx; ++j) z[j] += a->m.x0[j] - b->m.x0[j];
}

/* rho, the residuals of U = 0 from z0 at t (6 N + the terminal point's nz):
 * z0 in pts[0]'s coordinates, xp the pump's integral (z0's when pts[0] has
 * it; held over the steps of a point without one).  With one point
 * throughout the operations of the single design, to the bit. */
static void free_response(const mpc* const* pts, const double* z0, double xp, double t, double* rho) {
  const mpc* q = pts[0];
  const int N = q->N, n = q->m.nx;
  double z[HT_LQ_MAXZ], zn[HT_LQ_MAXZ];
  memcpy(z, z0, sizeof(double) * (size_t)q->nz);
  if (q->nz == n + 1) z[n + 1] = xp;
  const double dr_now = ht_lq_reference(&q->m, t) - q->m.T_off;
  const double dq_now = ht_schedule_value(&q->qs, t, q->Q_base) - q->m.Q0_W;
  for (int k = 0; k < N; ++k) {
    const mpc* p = pts[k];
    const int nz = p->nz;
    if (k > 0 && p != pts[k - 1]) move_state(pts[k - 1], p, z);
    double c[HT_LQ_NU] = {0, 0}; /* the commands' shift into p's coordinates */
    if (p != q)
      for (int i = 0; i < HT_LQ_NU; ++i) c[i] = q->m.u0[i] - p->m.u0[i];
    const double tk = t + k * q->hp;
    const double dr = q->preview ? ht_lq_reference(&p->m, tk) - p->m.T_off : dr_now;
    const double dq = q->preview ? ht_schedule_value(&q->qs, tk, q->Q_base) - p->m.Q0_W : dq_now;
    for (int r = 0; r < HT_LQ_NR; ++r) {
      double v = -p->se[r] * dr;
      for (int j = 0; j < nz; ++j) v += p->Sz[r * nz + j] * z[j];
      if (p != q) v += p->Su[r * HT_LQ_NU] * c[0] + p->Su[r * HT_LQ_NU + 1] * c[1];
      rho[k * HT_LQ_NR + r] = v;
    }
    for (int i = 0; i < nz; ++i) {
      double v = p->Bqz[i] * dq;
      for (int j = 0; j < nz; ++j) v += p->Az[i * nz + j] * z[j];
      if (p != q) v += p->Bz[i * HT_LQ_NU] * c[0] + p->Bz[i * HT_LQ_NU + 1] * c[1];
      zn[i] = v;
    }
    zn[n] -= q->hp * dr;
    if (nz == n + 1) zn[n + 1] = z[n + 1];
    memcpy(z, zn, sizeof(double) * (size_t)(n + HT_LQ_NI));
  }
  const mpc* pN = pts[N];
  if (pN != pts[N - 1]) move_state(pts[N - 1], pN, z);
  for (int r = 0; r < pN->nz; ++r) {
    double v = 0;
    for (int j = 0; j < pN->nz; ++j) v += pN->Rx[r * pN->nz + j] * z[j];
    rho[N * HT_LQ_NR + r] = v;
  }
}

/* The condensed prediction of the steps' laws pts (as free_response): M
 * (nrow x nv, zeroed by the caller; nrow = 6 N + pts[N]'s nz), the residual
 * rows of step k against the command of step j (Su_k on the diagonal, Sz_k
 * A_{k-1} .. A_{j+1} B_j below it, Rx_N A_{N-1} .. A_{j+1} B_j in the
 * terminal rows), and H = M'M.  The coordinates' shifts are constant: they
 * are in rho, not here.  Cost: N^2/2 products of an nz x nz by an nz x 2
 * matrix (4 nz^2 flops each) and the residual rows (24 nz flops per
 * block), and the Gram matrix's upper triangle, each entry over the rows
 * from the later column's step on: with N = 50 and nz = 8, 0.56 and 1.13
 * Mflop (the whole Gram matrix would be 3.1). */
static void condense(const mpc* const* pts, double* M, double* H) {
  const mpc* q = pts[0];
  const int N = q->N, n = q->m.nx, nu = HT_LQ_NU, nv = q->nv, nrow = HT_LQ_NR * N + pts[N]->nz;
  double v[HT_LQ_MAXZ * HT_LQ_NU], w[HT_LQ_MAXZ * HT_LQ_NU], T[HT_LQ_MAXZ * HT_LQ_NU];
  for (int j = 0; j < N; ++j) {
    const mpc* p = pts[j];
    for (int r = 0; r < HT_LQ_NR; ++r)
      for (int c = 0; c < nu; ++c) M[(j * HT_LQ_NR + r) * nv + 2 * j + c] = p->Su[r * nu + c];
    /* the state after step j per unit command of step j: B_j (the pump's
     * integral's row 0 when p has none) */
    memset(v, 0, sizeof v);
    memcpy(v, p->Bz, sizeof(double) * (size_t)(p->nz * nu));
    for (int k = j + 1; k < N; ++k) {
      const mpc* pk = pts[k];
      const int nz = pk->nz;
      for (int r = 0; r < HT_LQ_NR; ++r)
        for (int c = 0; c < nu; ++c) {
          double s = 0;
          for (int i = 0; i < nz; ++i) s += pk->Sz[r * nz + i] * v[i * nu + c];
          M[(k * HT_LQ_NR + r) * nv + 2 * j + c] = s;
        }
      ht_lq_mm(nz, nz, nu, pk->Az, v, w);
      if (nz == n + 1)
        for (int c = 0; c < nu; ++c) w[(n + 1) * nu + c] = v[(n + 1) * nu + c];
      memcpy(v, w, sizeof v);
    }
    const mpc* pN = pts[N];
    ht_lq_mm(pN->nz, pN->nz, nu, pN->Rx, v, T);
    for (int r = 0; r < pN->nz; ++r)
      for (int c = 0; c < nu; ++c) M[(N * HT_LQ_NR + r) * nv + 2 * j + c] = T[r * nu + c];
  }
  /* H = M'M: the rows of step k hold only the commands of steps j <= k, so
   * the sum for the pair (i, j >= i) starts at the rows of j's step (the
   * rows skipped are exact zeros: the same sum to the bit) */
  for (int i = 0; i < nv; ++i)
    for (int j = i; j < nv; ++j) {
      double s = 0;
      for (int r = (j / 2) * HT_LQ_NR; r < nrow; ++r) s += M[r * nv + i] * M[r * nv + j];
      H[i * nv + j] = H[j * nv + i] = s;
    }
}

/* One solve's QP at t from z0 (pts[0]'s coordinates) and the pump's
 * integral xp: the prediction's M and H (the point's own, or made for this
 * solve when its horizon crosses a switch: tv), g = M' rho, rho, and the
 * bounds of every step in the commands' coordinates (with constrained = 0
 * none).  force: the time-varying path even without a switch (tests). */
typedef struct qp {
  const mpc* p0;     /* the point at t                                  */
  int nv, nrow, crosses;
  const double *M, *H;
  double *tv, *g, *rho, *lo, *hi;
} qp;

static void qp_free(qp* o) {
  free(o->tv); free(o->g); free(o->rho); free(o->lo); free(o->hi);
  memset(o, 0, sizeof *o);
}

static int qp_make(const mpc* q0, const double* z0, double xp, double t, int constrained, int force, qp* o) {
  memset(o, 0, sizeof *o);
  const int N = q0->N;
  const mpc** pts = malloc(sizeof *pts * (size_t)(N + 1));
  if (!pts) return HT_ENOMEM;
  o->crosses = horizon_points(q0, t, pts);
  const mpc* p0 = pts[0];
  o->p0 = p0;
  o->nv = p0->nv;
  o->nrow = HT_LQ_NR * N + pts[N]->nz;
  const int nv = o->nv;
  o->g = malloc(sizeof(double) * (size_t)nv);
  o->rho = malloc(sizeof(double) * (size_t)o->nrow);
  o->lo = malloc(sizeof(double) * (size_t)nv);
  o->hi = malloc(sizeof(double) * (size_t)nv);
  if (o->crosses || force) o->tv = ht_lq_zeros(o->nrow * nv + nv * nv);
  if (!o->g || !o->rho || !o->lo || !o->hi || ((o->crosses || force) && !o->tv)) {
    free(pts);
    qp_free(o);
    return HT_ENOMEM;
  }
  if (o->tv) {
    condense(pts, o->tv, o->tv + o->nrow * nv);
    o->M = o->tv;
    o->H = o->tv + o->nrow * nv;
  } else {
    o->M = p0->M;
    o->H = p0->H;
  }
  free_response(pts, z0, xp, t, o->rho);
  for (int c = 0; c < nv; ++c) {
    double v = 0;
    for (int r = 0; r < o->nrow; ++r) v += o->M[r * nv + c] * o->rho[r];
    o->g[c] = v;
  }
  /* a step's bounds are its point's, in the commands' coordinates (about u0_0) */
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < 2; ++i) {
      const mpc* p = pts[k];
      const double sh = p == p0 ? 0.0 : p->m.u0[i] - p0->m.u0[i];
      o->lo[2 * k + i] = constrained ? (p == p0 ? p0->lo[i] : p->lo[i] + sh) : -1e30;
      o->hi[2 * k + i] = constrained ? (p == p0 ? p0->hi[i] : p->hi[i] + sh) : 1e30;
    }
  free(pts);
  return HT_OK;
}

static int mpc_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  const mpc* q0 = content;
  const ht_lq_model* m0 = &q0->m;
  const int n = m0->nx, nv = q0->nv, b0 = base(q0);
  double* xin = x + ht_lq_off_inner(m0);
  int rc = ht_lq_inner_before(m0, xin, t, s, a);
  if (rc < 0) return rc;
  double* xh = x;
  double* xi = x + n;
  double* up = x + ht_lq_off_u(m0);
  double* st = x + b0;
  double* z0s = st + S_N;
  double* U = z0s + n + HT_LQ_NI; /* z0: the point's nz (a point may have no pump integral) */
  double* wsd = U + nv;
  /* the point at t; the estimate xh is kept about the base point's x0, the
   * point's law works in its own deviation coordinates x - x0_p */
  int ip;
  const mpc* q = point_at(q0, t, &ip);
  const ht_lq_model* m = &q->m;
  double xc[HT_LQ_MAXX];
  if (q == q0) {
    ht_lq_correct(m, xh, up, s, xc);
  } else {
    double d[HT_LQ_MAXX];
    for (int j = 0; j < n; ++j) d[j] = xh[j] + m0->x0[j] - m->x0[j];
    ht_lq_correct(m, d, up, s, xc);
  }
  const double ref = ht_lq_reference(m, t), e = s->T_engine_K - ref;
  const double kidx = floor(t / q->hp + 1e-9);
  double u[HT_LQ_NU] = {up[0], up[1]};
  if (kidx > st[S_K]) {
    if (st[S_K] < 0) st[S_T0] = t; /* the first solve */
    /* a prediction step starts: solve the QP, warm-started one step on.
     * The commands U are about the point at t's u0 over the whole horizon
     * (a step on another point's law has its shift in rho), so after a
     * switch they move into the new point's coordinates; step j + shift of
     * the last solve was predicted on the law of its own time when that
     * horizon crossed the switch, the same as step j's now, so its working
     * set is kept then, and cleared when it was predicted on the old point */
    const int shift = st[S_K] < 0 ? 0 : (int)fmin(kidx - st[S_K], q->N);
    const mpc* qprev = point_of(q0, st[S_P]);
    const int moved = qprev != q, clear = moved && st[S_C] == 0.0;
    double *lam = malloc(sizeof(double) * (size_t)nv), *Uw = malloc(sizeof(double) * (size_t)nv);
    signed char* ws = malloc((size_t)nv);
    memcpy(z0s, xc, sizeof(double) * (size_t)n);
    z0s[n] = xi[0];
    z0s[n + 1] = xi[1]; /* the pump's integral also where q has none: a later step's point may */
    qp o;
    if (!lam || !Uw || !ws || qp_make(q0, z0s, z0s[n + 1], t, 1, 0, &o) != HT_OK) {
      free(lam); free(Uw); free(ws);
      return HT_ENOMEM;
    }
    for (int j = 0; j < nv; ++j) {
      const int src = j + 2 * shift < nv ? j + 2 * shift : nv - 2 + (j % 2);
      Uw[j] = U[src] + (moved ? qprev->m.u0[j % 2] - m->u0[j % 2] : 0.0);
      ws[j] = clear ? 0 : (signed char)wsd[src];
    }
    ht_boxqp_info info;
    rc = ht_boxqp_solve(nv, o.H, o.g, o.lo, o.hi, Uw, ws, lam, 20 * nv, &info);
    if (rc == 0) {
      memcpy(U, Uw, sizeof(double) * (size_t)nv);
      for (int j = 0; j < nv; ++j) wsd[j] = ws[j];
      st[S_K] = kidx;
      st[S_IT] = info.iterations;
      st[S_ACT] = info.active;
      st[S_T] = t;
      st[S_P] = ip;
      st[S_OFF] = q->fan_off_region && ws[0] < 0 && lam[0] > 0;
      st[S_C] = o.crosses;
      for (int k = 0; k < HT_LQ_NU; ++k) u[k] = m->u0[k] + U[k];
      if (st[S_OFF] != 0.0) u[0] = q->u_off;
    }
    qp_free(&o);
    free(lam); free(Uw); free(ws);
    if (rc != 0) return HT_ESOLVER;
  }
  /* the integral: after the warm-up held only while every command with a
   * range has its first move at a bound its push drives it into: for a
   * command with a steady gain on T_e in the design (the fan) the way that
   * gain removes the error (-du_r e: the fan cools a hot engine), for one
   * without (the pump) the integral's term in the LQ gain.  With the pump
   * at its bound the integral goes on and the QP, which knows the bounds,
   * moves the fan; with the fan at its floor (ram air the design did not
   * have, the fan off) it goes on through the pump, which then has the
   * authority the design model gives it none of (held there while the fan
   * sat at its floor, the integral gathered only the positive errors of
   * Test 2 under 35 kph ram air: e_ss 0.84 K, now 0.24 K).  In the warm-up (the engine
   * below the reference until it reaches it, or until the fan leaves the
   * floor it sat at) held while any first move sits at a bound the
   * integral's term in the LQ gain pushes into, and over the first
   * prediction step: its solve, from an estimate not yet corrected, can
   * leave both first moves inside their bounds (at t = 0 of Test 1 with
   * lq_weight_u_V 0.3: 2 s of a 17.5 K error, -35 K s, for a 1.1 K
   * overshoot).  Not held through the whole warm-up: a run that starts
   * just below a sine reference with the fan in its band (Test 2) may never
   * reach it without the integral */
  int at[HT_LQ_NU], work = 0;
  double push[HT_LQ_NU];
  const int ranged = ht_lq_ranged(m);
  const mpc* qs = point_of(q0, st[S_P]);
  for (int k = 0; k < HT_LQ_NU; ++k) {
    push[k] = -qs->Kp[k * qs->nz + n] * e;
    at[k] = wsd[k] < 0 ? -1 : wsd[k] > 0 ? 1 : 0;
    if ((ranged >> k & 1) && fabs(m->dur[k]) > 1e-6 * (fabs(m->dur[0]) + fabs(m->dur[1]))) work |= 1 << k;
  }
  if (st[S_W] == 0.0 && at[0] < 0) st[S_W] = 1.0;
  if (e >= 0 || (st[S_W] == 1.0 && at[0] == 0)) st[S_W] = 2.0;
  const int held_lq = ht_lq_held(at, push);
  if (!work) work = ranged; /* no steady gain anywhere (no design has none: ht_lq_model_build) */
  for (int k = 0; k < HT_LQ_NU; ++k)
    if (work >> k & 1) push[k] = -m->dur[k] * e;
  const int first = t < st[S_T0] + q->hp;
  const int stop = st[S_W] == 2.0 ? (ht_lq_held(at, push) & ranged) == ranged : held_lq != 0 || first;
  const double dxi = stop ? 0.0 : m0->h * e;
  const double dxp = ht_lq_dxp(m0, at[0] >= 0 && st[S_OFF] == 0.0, e, s->pump_rpm, m->y0[3]);
  if (q == q0) return ht_lq_finish(m0, x, xc, dxi, dxp, u, t, a);
  double xn[HT_LQ_MAXX];
  ht_lq_predict(m, xc, u, t, xn);
  for (int j = 0; j < n; ++j) xn[j] += m->x0[j] - m0->x0[j];
  return ht_lq_finish_at(m0, x, xn, dxi, dxp, u, t, a);
}

static void mpc_free(void* content) {
  mpc* q = content;
  if (!q) return;
  if (q->pt)
    for (int i = 0; i < ht_lq_sched_points(&q->sc); ++i)
      if (q->pt[i] != q) mpc_free(q->pt[i]);
  free(q->pt);
  free(q->Az); free(q->Bz); free(q->Bqz); free(q->Rx); free(q->M); free(q->H); free(q->Kp);
  ht_lq_model_free(&q->m);
  free(q);
}

static const ht_controller_ops k_mpc_ops = {.name = "mpc", .state_size = mpc_state_size, .reset = mpc_reset,
                                            .step = mpc_step, .next_event = ht_lq_law_next_event,
                                            .event = ht_lq_law_event, .free = mpc_free,
                                            .reference = ht_lq_law_reference};

static double key_or(const ht_config* c, const char* k, double def) {
  double v;
  return ht_config_get(c, k, &v) == HT_OK ? v : def;
}

/* the grid model, the terminal cost, the condensed matrices */
static int design(mpc* q) {
  const int n = q->m.nx, nz = ht_lq_nz(&q->m), nu = HT_LQ_NU, N = q->N, nv = 2 * N;
  q->nz = nz;
  q->nv = nv;
  q->nrow = HT_LQ_NR * N + nz;
  double *Ad = ht_lq_zeros(n * n), *Bd = ht_lq_zeros(n * nu), *Bqd = ht_lq_zeros(n);
  double* X = ht_lq_zeros(nz * nz);
  q->Az = ht_lq_zeros(nz * nz); q->Bz = ht_lq_zeros(nz * nu); q->Bqz = ht_lq_zeros(nz);
  q->Rx = ht_lq_zeros(nz * nz); q->M = ht_lq_zeros(q->nrow * nv); q->H = ht_lq_zeros(nv * nv);
  q->Kp = ht_lq_zeros(nu * nz);
  int rc = HT_ENOMEM;
  if (!Ad || !Bd || !Bqd || !X || !q->Az || !q->Bz || !q->Bqz || !q->Rx || !q->M || !q->H || !q->Kp)
    goto out;
  rc = HT_ESOLVER;
  if (ht_lq_discretize(&q->m, q->hp, Ad, Bd, Bqd)) goto out;
  ht_lq_augment(&q->m, q->hp, Ad, Bd, q->Az, q->Bz);
  for (int i = 0; i < n; ++i) q->Bqz[i] = Bqd[i];
  ht_lq_stage(&q->m, q->Sz, q->Su, q->se);
  if (ht_lq_gain(&q->m, q->Az, q->Bz, q->Kp, X)) goto out;
  /* X = Rx' Rx: dpotrf on the (symmetric) row-major X gives Rx upper in column-major,
   * i.e. its transpose in row-major: take the lower triangle of the result */
  {
    double* F = ht_lq_zeros(nz * nz);
    if (!F) goto out;
    memcpy(F, X, sizeof(double) * (size_t)(nz * nz));
    int info = 0;
    info = LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'U', nz, F, nz);
    if (info == 0) {
      /* column-major upper U (F[i + j nz], i <= j): Rx[i][j] = U(i, j) */
      for (int i = 0; i < nz; ++i)
        for (int j = 0; j < nz; ++j) q->Rx[i * nz + j] = i <= j ? F[i + j * nz] : 0.0;
    } else {
      /* X only positive semidefinite (a direction the stage cost does not see,
       * e.g. a line pressure with undamped rotors): X = V L V', Rx = L^1/2 V'
       * with the eigenvalues below zero (round-off) taken as zero */
      memcpy(F, X, sizeof(double) * (size_t)(nz * nz));
      double w[HT_LQ_MAXZ], wq;
      info = LAPACKE_dsyev_work(LAPACK_COL_MAJOR, 'V', 'U', nz, F, nz, w, &wq, -1); /* workspace query */
      const int lwork = info == 0 ? (int)wq : 0;
      double* work = lwork > 0 ? malloc(sizeof(double) * (size_t)lwork) : NULL;
      if (work) info = LAPACKE_dsyev_work(LAPACK_COL_MAJOR, 'V', 'U', nz, F, nz, w, work, lwork);
      free(work);
      if (!work || info != 0) {
        free(F);
        goto out;
      }
      /* column-major eigenvectors: V(j, i) = F[j + i nz] */
      for (int i = 0; i < nz; ++i) {
        const double r = w[i] > 0 ? sqrt(w[i]) : 0.0;
        for (int j = 0; j < nz; ++j) q->Rx[i * nz + j] = r * F[j + i * nz];
      }
    }
    free(F);
  }
  /* the condensed prediction: one law over the whole horizon */
  {
    const mpc** pts = malloc(sizeof *pts * (size_t)(N + 1));
    rc = HT_ENOMEM;
    if (!pts) goto out;
    for (int k = 0; k <= N; ++k) pts[k] = q;
    condense(pts, q->M, q->H);
    free(pts);
  }
  rc = HT_OK;
out:
  free(Ad); free(Bd); free(Bqd); free(X);
  return rc;
}

/* The law of cm's base inputs into q; the heater schedule and its base (the
 * preview) from c. */
static int mpc_build(const ht_config* c, const ht_config* cm, mpc* q, char* err, size_t errlen) {
  int rc = ht_lq_model_build(cm, "mpc", q->sc.design, &q->m, err, errlen);
  if (rc != HT_OK) return rc;
  q->N = (int)floor(key_or(c, "mpc_horizon", 50.0) + 0.5);
  q->hp = fmax(key_or(c, "mpc_step_s", 2.0), q->m.h);
  q->preview = key_or(c, "mpc_preview", 1.0) > 0.5;
  q->preview_points = key_or(c, "mpc_preview_points", 1.0) > 0.5;
  q->qs = c->sched[HT_IN_Q_IN];
  q->Q_base = key_or(c, "Q_in_W", q->m.Q0_W);
  q->m.qs = &q->qs; /* the estimator's known heater power */
  q->m.Q_base = q->Q_base;
  const double fan_on = key_or(c, "mpc_u_fan_on_V", 0.0);
  q->u_off = q->m.u_lo[0];
  q->fan_off_region = fan_on > q->m.u_lo[0];
  const double lo_abs[2] = {fmax(q->m.u_lo[0], fan_on), q->m.u_lo[1]};
  for (int k = 0; k < 2; ++k) {
    q->lo[k] = lo_abs[k] - q->m.u0[k];
    q->hi[k] = q->m.u_hi[k] - q->m.u0[k];
    if (q->lo[k] > q->hi[k]) q->lo[k] = q->hi[k];
  }
  rc = design(q);
  if (rc != HT_OK) ht_format_error(err, errlen, "mpc: the design failed (%s)", ht_code_name(rc));
  return rc;
}

/* One point's law (ht_lq_sched_design): the design at its inputs ci. */
static void* mpc_point(const ht_config* c, const ht_config* ci, const void* base, char* err,
                       size_t errlen, int* rc) {
  const mpc* q = base;
  mpc* p = calloc(1, sizeof *p);
  if (!p) {
    *rc = HT_ENOMEM;
    return NULL;
  }
  p->sc = q->sc;
  p->sc.nq = p->sc.nv = 1;
  *rc = mpc_build(c, ci, p, err, errlen);
  return p;
}

int ht_mpc_create(const ht_config* c, ht_controller* out, char* err, size_t errlen) {
  return ht_mpc_create_opts(c, NULL, out, err, errlen);
}

int ht_mpc_create_opts(const ht_config* c, const ht_design_options* o, ht_controller* out, char* err,
                       size_t errlen) {
  if (!c || !out) return HT_EINVAL;
  if (err && errlen) err[0] = '\0';
  int rc = ht_lq_check_config(c, "mpc", err, errlen);
  if (rc != HT_OK) return rc;
  /* designed on o's design configuration (NULL: on c) */
  ht_config* dc = NULL;
  rc = ht_lq_design_config(c, o, &dc, err, errlen);
  if (rc != HT_OK) return rc;
  const ht_config* cd = dc ? dc : c;
  mpc* q = calloc(1, sizeof *q);
  if (!q) {
    ht_config_free(&dc);
    return HT_ENOMEM;
  }
  rc = ht_lq_sched_init(cd, "mpc", &q->sc, err, errlen);
  q->sc.design = o;
  if (rc == HT_OK) rc = mpc_build(c, cd, q, err, errlen);
  const int np = ht_lq_sched_points(&q->sc);
  if (rc == HT_OK && np > 1) {
    /* one design per point of the grid, each at its inputs */
    q->pt = calloc((size_t)np, sizeof *q->pt);
    rc = q->pt ? ht_lq_sched_design(cd, &q->sc, "mpc", q, q->pt, mpc_point, mpc_free, err, errlen)
               : HT_ENOMEM;
  }
  /* the run's heater power and schedules on a law designed elsewhere (the
   * preview's heater schedule is the run's: mpc_build read it off c) */
  if (rc == HT_OK && dc) rc = ht_lq_bind_run(&q->m, &q->sc, c, err, errlen);
  if (rc == HT_OK && dc && q->pt)
    for (int i = 0; i < np; ++i) {
      mpc* p = q->pt[i];
      p->qs = q->qs, p->Q_base = q->Q_base, p->m.Q_base = q->Q_base;
    }
  ht_config_free(&dc);
  q->sc.design = NULL;
  if (q->pt)
    for (int i = 0; i < np; ++i)
      if (q->pt[i]) ((mpc*)q->pt[i])->sc.design = NULL;
  if (rc != HT_OK) {
    if (err && !err[0]) ht_format_error(err, errlen, "mpc: the design failed (%s)", ht_code_name(rc));
    mpc_free(q);
    return rc;
  }
  out->content = q;
  out->ops = &k_mpc_ops;
  return HT_OK;
}

/* ---- inspection (mpc.h) ---- */
int ht_mpc_is(const ht_controller* c) { return c && c->ops == &k_mpc_ops; }

int ht_mpc_get_dims(const ht_controller* c, ht_mpc_dims* d) {
  if (!ht_mpc_is(c) || !d) return HT_EINVAL;
  const mpc* q = c->content;
  d->nz = q->nz;
  d->N = q->N;
  d->step_s = q->hp;
  for (int k = 0; k < 2; ++k) d->lo[k] = q->lo[k], d->hi[k] = q->hi[k], d->u0[k] = q->m.u0[k];
  d->u_off_V = q->u_off;
  return HT_OK;
}

int ht_mpc_inspect(const ht_controller* c, const double* x, ht_mpc_sample* s) {
  if (!ht_mpc_is(c) || !x || !s) return HT_EINVAL;
  const mpc* q = c->content;
  const double* st = x + base(q);
  const double* z0 = st + S_N;
  const double* U = z0 + q->m.nx + HT_LQ_NI;
  memset(s, 0, sizeof *s);
  s->solve_index = (long)st[S_K];
  s->iterations = (int)st[S_IT];
  s->active = (int)st[S_ACT];
  s->fan_off = st[S_OFF] != 0.0;
  s->t_solve_s = st[S_T];
  s->du0[0] = U[0];
  s->du0[1] = U[1];
  s->point = (int)st[S_P];
  if (s->solve_index < 0) return HT_OK;
  /* the QP of that solve, rebuilt from its initial state and time */
  qp o;
  const int rc = qp_make(q, z0, z0[q->m.nx + 1], st[S_T], 1, 0, &o);
  if (rc != HT_OK) return rc;
  s->crosses = o.crosses;
  /* relative to the gradient's scale */
  double gs = 0;
  for (int i = 0; i < o.nv; ++i) gs = fmax(gs, fabs(o.g[i]));
  s->kkt = ht_boxqp_kkt(o.nv, o.H, o.g, o.lo, o.hi, U, 1e-12) / fmax(gs, 1e-300);
  qp_free(&o);
  return HT_OK;
}

int ht_mpc_first_move(const ht_controller* c, const double* z0, double t, int constrained, double* du) {
  if (!ht_mpc_is(c) || !z0 || !du) return HT_EINVAL;
  const mpc* q = c->content;
  int ip;
  const mpc* p0 = point_at(q, t, &ip);
  const int n = q->m.nx;
  qp o;
  int rc = qp_make(q, z0, p0->nz == n + 2 ? z0[n + 1] : 0.0, t, constrained, 0, &o);
  if (rc != HT_OK) return rc;
  double* U = calloc((size_t)o.nv, sizeof(double));
  signed char* ws = calloc((size_t)o.nv, 1);
  rc = HT_ENOMEM;
  if (U && ws) {
    ht_boxqp_info info;
    rc = ht_boxqp_solve(o.nv, o.H, o.g, o.lo, o.hi, U, ws, NULL, 20 * o.nv, &info) == 0 && info.converged ? HT_OK : HT_ESOLVER;
    du[0] = U[0];
    du[1] = U[1];
  }
  free(U); free(ws);
  qp_free(&o);
  return rc;
}

const struct ht_lq_model* ht_mpc_model(const ht_controller* c) {
  return ht_mpc_is(c) ? &((const mpc*)c->content)->m : NULL;
}

int ht_mpc_lq_gain(const ht_controller* c, double* K) {
  if (!ht_mpc_is(c) || !K) return HT_EINVAL;
  const mpc* q = c->content;
  memcpy(K, q->Kp, sizeof(double) * (size_t)(2 * q->nz));
  return HT_OK;
}

int ht_mpc_points(const ht_controller* c) {
  return ht_mpc_is(c) ? ht_lq_sched_points(&((const mpc*)c->content)->sc) : 0;
}

int ht_mpc_point(const ht_controller* c, int i, double* Q_in_W, double* v_ram_ms, int* own, ht_mpc_dims* d,
                 const double** K, const double** H) {
  if (!ht_mpc_is(c) || i < 0 || i >= ht_mpc_points(c)) return HT_EINVAL;
  const mpc* q0 = c->content;
  const mpc* q = point_of(q0, i);
  if (Q_in_W) *Q_in_W = q0->sc.Qg[i / q0->sc.nv];
  if (v_ram_ms) *v_ram_ms = q0->sc.vg[i % q0->sc.nv];
  if (own) *own = i == q0->sc.base || q != q0;
  if (d) {
    d->nz = q->nz;
    d->N = q->N;
    d->step_s = q->hp;
    for (int k = 0; k < 2; ++k) d->lo[k] = q->lo[k], d->hi[k] = q->hi[k], d->u0[k] = q->m.u0[k];
    d->u_off_V = q->u_off;
  }
  if (K) *K = q->Kp;
  if (H) *H = q->H;
  return HT_OK;
}

int ht_mpc_prediction(const ht_controller* c, const double* z0, double xp, double t, const double* U,
                      int force, double* r, int* nrow, int* crosses) {
  if (!ht_mpc_is(c) || !z0 || !U || !r) return HT_EINVAL;
  qp o;
  const int rc = qp_make(c->content, z0, xp, t, 0, force, &o);
  if (rc != HT_OK) return rc;
  for (int i = 0; i < o.nrow; ++i) {
    double v = o.rho[i];
    for (int j = 0; j < o.nv; ++j) v += o.M[i * o.nv + j] * U[j];
    r[i] = v;
  }
  if (nrow) *nrow = o.nrow;
  if (crosses) *crosses = o.crosses;
  qp_free(&o);
  return HT_OK;
}

int ht_mpc_grid_model(const ht_controller* c, int i, ht_mpc_grid* g) {
  if (!ht_mpc_is(c) || !g || i < 0 || i >= ht_mpc_points(c)) return HT_EINVAL;
  const mpc* q = point_of(c->content, i);
  *g = (ht_mpc_grid){.nx = q->m.nx, .nz = q->nz, .step_s = q->hp, .Q0_W = q->m.Q0_W, .T_off = q->m.T_off,
                     .Az = q->Az, .Bz = q->Bz, .Bqz = q->Bqz, .Sz = q->Sz, .Su = q->Su, .se = q->se,
                     .Rx = q->Rx, .x0 = q->m.x0, .u0 = q->m.u0, .lo = q->lo, .hi = q->hi};
  return HT_OK;
}
