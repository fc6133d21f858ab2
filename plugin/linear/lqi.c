/* lqi.c -- the LQI control law (hydrotherm_control.h).
 *
 * Design (ht_lqi_create) on the shared linear model of lq.c (operating point,
 * linearization, ZOH at the controller period h, Kalman filter, reference
 * feedforward): the state augmented with xi, xi+ = xi + h (T_e - T_ref)
 * (ht_lq_augment), the gain of the stage cost of lq.c (ht_lq_gain: tracking
 * error, integral, linearized hydraulic power, commands; keys lq_weight_*).
 *
 * Runtime, per sample: correct the state estimate with the sensors, command
 * u = u0 + du_r r - K_x (x^ - dx_r r) - K_i xi + the preview's shift (the
 * optimal feedforward of the reference over the next lqi_preview_s and of
 * the heater power now, "LQ preview" below) clamped to [floor, u_max]
 * (the PID's floors), integrate the error unless that would wind a held
 * command further (ht_lq_held), predict the estimate to the next sample.
 * The integral's gain is almost all the pump's, which has almost no steady
 * gain on T_e: while the pump is held at a bound, a trim integral on the fan
 * (the built-in PID's integral gain) takes the steady work, so a fixed
 * reference is held on a plant the law was not designed on.  The heater power
 * comes from the scenario's built-in law (stepped along, its valve commands
 * discarded), so heat schedules are kept.
 *
 * Scheduled (lq_schedule = 1, lq.h): one design per grid point; at a sample
 * the laws of the points of nonzero weight each correct the estimate in
 * their own deviation coordinates (the estimate is kept about the base
 * point's states), command and predict, and the commands and predictions
 * are blended by the weights.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_control.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "hydrotherm/hydrotherm_rig.h"
#include "world_internal.h" /* ht_world_adopt_controller_ */
#include "ht_base.h"
#include "lq.h"
#include "lqi.h"
#include "rig.h" /* ht_bench_controller_params */

typedef struct lqi {
  ht_lq_model m;
  double *Kx, Ki[2 * HT_LQ_NU]; /* 2*nx; the error integral's gains (fan, pump),
                                   then the pump integral's (0 unless ht_lq_ni 2) */
  int P;                    /* preview steps (lqi_preview_s / h; 0: none)   */
  double* Kr;               /* the preview's gains on the reference deviation
                               at t + j h, j = 0..P (2 each)                */
  double KqS[HT_LQ_NU];     /* the sum of its gains on the heater power's
                               over the window (the power held at its value
                               now)                                         */
  double Cc[HT_LQ_NU], Cs[HT_LQ_NU]; /* sum_j Kr_j cos(w j h), sum_j Kr_j sin(w j h):
                               the sine reference's preview in closed form  */
  double kt;                /* the fan's trim: V per K s of its integral (the
                               built-in PID's integral gain on the fan, the
                               sign that cools a hot engine)               */
  ht_lq_sched sc;           /* the design points (lq_schedule)              */
  void** pt;                /* their laws (lqi), pt[sc.base] = this; NULL: one */
} lqi;
_Static_assert(offsetof(lqi, m) == 0, "ht_lq_law_event and _next_event take the content as its model");

/* ---- the law ---- */
/* the state: [xh nx][xi][xp][u_prev 2][inner][xt][reached]: the LQ law's error
 * integral xi, the pump's integral xp, the fan's trim integral xt, and 1 once
 * the engine has reached the reference (the end of the warm-up) */
static int lqi_off_trim(const lqi* q) { return ht_lq_off_inner(&q->m) + q->m.inner_n; }

static int lqi_state_size(const void* content) {
  const lqi* q = content;
  return lqi_off_trim(q) + 2;
}

static void lqi_reset(const void* content, double* x) {
  const lqi* q = content;
  ht_lq_reset(&q->m, x);
  x[lqi_off_trim(q)] = 0.0;
  x[lqi_off_trim(q) + 1] = 0.0;
}

/* ---- LQ preview (lqi_preview_s) ----
 * Without preview the law is the LQ regulator about the steady state of the
 * reference now, z_r r (z_r = [dx_r; 0; 0]) and u_r r (u_r = du_r): optimal
 * for a reference that stays where it is.  The reference and the heater
 * power the law asks for are known ahead (the scenario's sine and Q_in
 * schedule; on a bench the controller commands both), and on a sine a law
 * that only reacts lags and overshoots it: Test 12 on the bench set, T_e
 * swings 1.39 K for the reference's 1.11 K, 8 deg late (e_ss 0.34 K; the MPC
 * with mpc_preview = 0 gives the same, 0.35 K).
 *
 * In the deviations zh = z - z_r r_k, uh = u - u_r r_k of that steady state
 * the same plant and stage cost read
 *   zh+ = Az zh + Bz uh + d_k,  d_k = c_r r_k + z_r (r_k - r_k+1) + Bqz dQ_k
 *   stage |Sz zh + Su uh + c_s r_k|^2
 * (c_r = Az z_r + Bz u_r - z_r - h e_xi: zero but for the pump integral's
 * row, the pump speed the reference's steady commands move; c_s = Sz z_r +
 * Su u_r - se: zero but for the power's row; dQ the heater power less the
 * design's).  With the value function zh'X zh + 2 s_k'zh + const (X the
 * law's own Riccati solution) the optimal command is uh_k = -K zh_k + v_k,
 *   v_k = -S^-1 (Bz'(X d_k + s_k+1) + Su'c_s r_k),  S = R + Bz'X Bz,
 *   s_k = Ac'(X d_k + s_k+1) + (Sz' - K'Su') c_s r_k,  Ac = Az - Bz K,
 * backwards from s_P = 0 at the end of a window of P steps (beyond it the
 * reference is taken to stay, as the law without preview takes it now): a
 * linear map of the known future, v_0 = sum_j Kr_j r_j + sum_j Kq_j dQ_j.
 * P = 0 is the law without preview.  This is the problem the MPC solves over
 * its horizon (the same stage cost and model in other coordinates), so on
 * the MPC's grid and with its horizon the two agree (tests/test_lqi.c). */
int ht_lqi_preview_gains(const ht_lq_model* m, double h, const double* Az, const double* Bz,
                         const double* Bqz, const double* K, const double* X, int P, double* Kr,
                         double* Kq) {
  const int n = m->nx, nz = ht_lq_nz(m), nu = HT_LQ_NU, nr = HT_LQ_NR;
  if (P < 1) return HT_EINVAL;
  double Sz[HT_LQ_NR * HT_LQ_MAXZ], Su[HT_LQ_NR * HT_LQ_NU], se[HT_LQ_NR];
  ht_lq_stage(m, Sz, Su, se);
  double zr[HT_LQ_MAXZ] = {0}, cr[HT_LQ_MAXZ], cs[HT_LQ_NR], f[HT_LQ_MAXZ], sc[HT_LQ_NU];
  double a[HT_LQ_MAXZ], b[HT_LQ_MAXZ], qv[HT_LQ_MAXZ];
  for (int j = 0; j < n; ++j) zr[j] = m->dxr[j];
  for (int i = 0; i < nz; ++i) {
    double v = -zr[i];
    for (int j = 0; j < nz; ++j) v += Az[i * nz + j] * zr[j];
    for (int k = 0; k < nu; ++k) v += Bz[i * nu + k] * m->dur[k];
    cr[i] = v;
  }
  cr[n] -= h; /* the integral of T_e - T_ref: xi+ = xi + h (T_e - r) */
  for (int r = 0; r < nr; ++r) {
    double v = -se[r];
    for (int j = 0; j < nz; ++j) v += Sz[r * nz + j] * zr[j];
    for (int k = 0; k < nu; ++k) v += Su[r * nu + k] * m->dur[k];
    cs[r] = v;
  }
  for (int k = 0; k < nu; ++k) {
    double v = 0;
    for (int r = 0; r < nr; ++r) v += Su[r * nu + k] * cs[r];
    sc[k] = v;
  }
  for (int i = 0; i < nz; ++i) {
    double v = 0;
    for (int r = 0; r < nr; ++r) v += Sz[r * nz + i] * cs[r];
    for (int k = 0; k < nu; ++k) v -= K[k * nz + i] * sc[k];
    f[i] = v;
  }
  for (int i = 0; i < nz; ++i) {
    double va = 0, vb = 0, vq = 0;
    for (int j = 0; j < nz; ++j) {
      va += X[i * nz + j] * (cr[j] + zr[j]);
      vb += X[i * nz + j] * zr[j];
      vq += X[i * nz + j] * Bqz[j];
    }
    a[i] = va, b[i] = vb, qv[i] = vq;
  }
  /* S = Su'Su + Bz'X Bz and its inverse (2 x 2, positive definite) */
  double S[4];
  for (int k = 0; k < nu; ++k)
    for (int l = 0; l < nu; ++l) {
      double v = 0;
      for (int r = 0; r < nr; ++r) v += Su[r * nu + k] * Su[r * nu + l];
      for (int i = 0; i < nz; ++i)
        for (int j = 0; j < nz; ++j) v += Bz[i * nu + k] * X[i * nz + j] * Bz[j * nu + l];
      S[k * nu + l] = v;
    }
  const double det = S[0] * S[3] - S[1] * S[2];
  if (!(det > 0)) return HT_ESOLVER;
  const double Si[4] = {S[3] / det, -S[1] / det, -S[2] / det, S[0] / det};
  double *Ac = ht_lq_zeros(nz * nz), *Y = ht_lq_zeros(nz * nu), *Yn = ht_lq_zeros(nz * nu);
  if (!Ac || !Y || !Yn) {
    free(Ac); free(Y); free(Yn);
    return HT_ENOMEM;
  }
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < nz; ++j) {
      double v = Az[i * nz + j];
      for (int k = 0; k < nu; ++k) v -= Bz[i * nu + k] * K[k * nz + j];
      Ac[i * nz + j] = v;
    }
  /* raw coefficients (before -S^-1) into Kr, Kq: step 0 from Bz and the stage
   * term, step k >= 1 through Y_k = Ac^(k-1) Bz, Y_k'Ac'X = Y_k+1'X */
  memset(Kr, 0, sizeof(double) * (size_t)(nu * (P + 1)));
  memcpy(Y, Bz, sizeof(double) * (size_t)(nz * nu));
  for (int k = 0; k < nu; ++k) {
    double va = sc[k], vb = 0, vq = 0;
    for (int i = 0; i < nz; ++i) va += Bz[i * nu + k] * a[i], vb += Bz[i * nu + k] * b[i], vq += Bz[i * nu + k] * qv[i];
    Kr[k] += va;
    Kr[nu + k] -= vb;
    Kq[k] = vq;
  }
  for (int s = 1; s < P; ++s) {
    ht_lq_mm(nz, nz, nu, Ac, Y, Yn);
    for (int k = 0; k < nu; ++k) {
      double va = 0, vb = 0, vq = 0;
      for (int i = 0; i < nz; ++i) {
        va += Yn[i * nu + k] * a[i] + Y[i * nu + k] * f[i];
        vb += Yn[i * nu + k] * b[i];
        vq += Yn[i * nu + k] * qv[i];
      }
      Kr[s * nu + k] += va;
      Kr[(s + 1) * nu + k] -= vb;
      Kq[s * nu + k] = vq;
    }
    double* t = Y;
    Y = Yn, Yn = t;
  }
  for (int s = 0; s <= P; ++s) {
    double* g[2] = {Kr + s * nu, s < P ? Kq + s * nu : NULL};
    for (int w = 0; w < 2; ++w) {
      if (!g[w]) continue;
      const double r0 = g[w][0], r1 = g[w][1];
      g[w][0] = -(Si[0] * r0 + Si[1] * r1);
      g[w][1] = -(Si[2] * r0 + Si[3] * r1);
    }
  }
  free(Ac); free(Y); free(Yn);
  return HT_OK;
}

/* The preview's command shift at t from the law's gains (lqi_preview_s > 0):
 * the sine reference's part in closed form (sin(w (t + j h)) = sin wt cos wjh
 * + cos wt sin wjh: the form of ht_lq_reference), the heater power's with
 * the power held at its value now over the window (sum_j Kq_j dQ(t)): the
 * known heat now, not its steps ahead.  Previewed, a step of the Q_in
 * schedule is met by cooling or warming before it (the quadratic cost
 * spreads the error over both sides): Test 3's e_max 0.140 K and Test 4's
 * 0.164 K previewed against 0.019 and 0.031 K held; a scheduled law
 * (lq_schedule) switches to the step's design point at the step itself. */
static void preview_shift(const lqi* q, double t, double* v) {
  v[0] = v[1] = 0.0;
  if (!q->P) return;
  const ht_lq_model* m = &q->m;
  if (m->T_amp != 0.0) {
    const double w = 2.0 * 3.14159265358979323846 / m->T_per, sn = sin(w * t), cn = cos(w * t);
    for (int k = 0; k < HT_LQ_NU; ++k) v[k] += m->T_amp * (sn * q->Cc[k] + cn * q->Cs[k]);
  }
  const double dq = m->qs ? ht_schedule_value(m->qs, t, m->Q_base) - m->Q0_W : 0.0;
  for (int k = 0; k < HT_LQ_NU; ++k) v[k] += q->KqS[k] * dq;
}

/* one point's command before its bounds from its corrected estimate xc (its
 * own deviation coordinates), the integrals xi, xp and the fan's trim xt */
static void point_command(const lqi* q, const double* xc, const double* xi, double xt, double dr, double t,
                          double* v) {
  const ht_lq_model* m = &q->m;
  double pv[HT_LQ_NU];
  preview_shift(q, t, pv);
  for (int k = 0; k < HT_LQ_NU; ++k) {
    double u = m->u0[k] + m->dur[k] * dr - q->Ki[k] * xi[0] - q->Ki[HT_LQ_NU + k] * xi[1] +
               (k == 0 ? q->kt * xt : 0.0) + pv[k];
    for (int j = 0; j < m->nx; ++j) u -= q->Kx[k * m->nx + j] * (xc[j] - m->dxr[j] * dr);
    v[k] = u;
  }
}

static int lqi_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  const lqi* q = content;
  const ht_lq_model* m = &q->m;
  const int n = m->nx;
  /* the built-in law: the heater power it asks for */
  double* xin = x + ht_lq_off_inner(m);
  int rc = ht_lq_inner_before(m, xin, t, s, a);
  if (rc < 0) return rc;
  double* xh = x;
  double* xi = x + n;
  double* up = x + ht_lq_off_u(m);
  double* xt = x + lqi_off_trim(q);
  const double ref = ht_lq_reference(m, t), dr = ref - m->T_off, e = s->T_engine_K - ref;
  /* the design points at t: the estimate xh is kept about the base point's
   * x0; each point corrects, commands and predicts in its own deviation
   * coordinates, x - x0_p, and the results are blended by the weights */
  int idx[4];
  double wt[4];
  const int np = q->pt ? ht_lq_sched_weights(&q->sc, t, idx, wt) : 1;
  if (!q->pt) idx[0] = 0, wt[0] = 1.0;
  double xc[HT_LQ_MAXX], xcp[4][HT_LQ_MAXX], want[HT_LQ_NU] = {0, 0}, Ki[HT_LQ_NU] = {0, 0}, rpm0 = 0;
  const lqi* pp[4];
  for (int i = 0; i < np; ++i) {
    pp[i] = q->pt ? q->pt[idx[i]] : q;
    const ht_lq_model* pm = &pp[i]->m;
    double v[HT_LQ_NU];
    if (pp[i] == q) {
      ht_lq_correct(m, xh, up, s, xcp[i]);
    } else {
      double d[HT_LQ_MAXX];
      for (int j = 0; j < n; ++j) d[j] = xh[j] + m->x0[j] - pm->x0[j];
      ht_lq_correct(pm, d, up, s, xcp[i]);
    }
    point_command(pp[i], xcp[i], xi, xt[0], dr, t, v);
    if (np == 1) {
      want[0] = v[0], want[1] = v[1], Ki[0] = pp[i]->Ki[0], Ki[1] = pp[i]->Ki[1], rpm0 = pm->y0[3];
    } else {
      for (int k = 0; k < HT_LQ_NU; ++k) want[k] += wt[i] * v[k], Ki[k] += wt[i] * pp[i]->Ki[k];
      rpm0 += wt[i] * pm->y0[3];
    }
  }
  double u[HT_LQ_NU], push[HT_LQ_NU];
  int at[HT_LQ_NU];
  for (int k = 0; k < HT_LQ_NU; ++k) {
    double v = want[k];
    if (!(v >= m->u_lo[k])) v = m->u_lo[k];
    if (v > m->u_hi[k]) v = m->u_hi[k];
    at[k] = v == want[k] ? 0 : want[k] < v ? -1 : 1;
    push[k] = -Ki[k] * e;
    u[k] = v;
  }
  /* anti-windup: the LQ law's integral stops while a command is held at a
   * bound it pushes into (ht_lq_held).  Its gain is almost all the pump's
   * (the pump is the fast valve), which has almost no steady gain on T_e:
   * with the pump held (at its ceiling on a plant that needs more cooling
   * than the design's, at its floor on one that needs less) the integral
   * would leave a steady offset, so then the fan's trim integrates the
   * error, unless the fan is itself held at a bound the trim pushes into.
   * What it gathered in the warm-up (the engine below the reference, the
   * pump at its floor) is dropped when the engine first reaches the
   * reference: held over, it would keep the fan off for an overshoot */
  if (e >= 0 && xt[1] == 0.0) xt[0] = 0.0, xt[1] = 1.0;
  const int held = ht_lq_held(at, push);
  /* on poppet valves with the pump's duty the law's (lq_poppet_pump) the fan
   * held at its floor (off: ram air the design did not have) leaves the pump
   * the authority, and the integral moves it: it stops with the pump held */
  const double dxi = (m->pump_duty ? held & 2 : held) ? 0.0 : m->h * e;
  if (held & 2) {
    const int at_t[HT_LQ_NU] = {at[0], 0};
    const double push_t[HT_LQ_NU] = {q->kt * e, 0.0};
    if (!(ht_lq_held(at_t, push_t) & 1)) xt[0] += m->h * e;
  }
  const double dxp = ht_lq_dxp(m, at[0] >= 0, e, s->pump_rpm, rpm0);
  if (np == 1 && pp[0] == q) return ht_lq_finish(m, x, xcp[0], dxi, dxp, u, t, a);
  /* the blended prediction, about the base point */
  double xn[HT_LQ_MAXX];
  memset(xn, 0, sizeof(double) * (size_t)n);
  for (int i = 0; i < np; ++i) {
    const ht_lq_model* pm = &pp[i]->m;
    ht_lq_predict(pm, xcp[i], u, t, xc);
    for (int j = 0; j < n; ++j) xn[j] += wt[i] * (xc[j] + pm->x0[j] - m->x0[j]);
  }
  return ht_lq_finish_at(m, x, xn, dxi, dxp, u, t, a);
}

static void lqi_free(void* content) {
  lqi* q = content;
  if (!q) return;
  if (q->pt)
    for (int i = 0; i < ht_lq_sched_points(&q->sc); ++i)
      if (q->pt[i] != q) lqi_free(q->pt[i]);
  free(q->pt);
  free(q->Kx);
  free(q->Kr);
  ht_lq_model_free(&q->m);
  free(q);
}

static const ht_controller_ops k_lqi_ops = {.name = "lqi", .state_size = lqi_state_size, .reset = lqi_reset,
                                            .step = lqi_step, .next_event = ht_lq_law_next_event,
                                            .event = ht_lq_law_event, .free = lqi_free,
                                            .reference = ht_lq_law_reference};

/* The refusals both model-based laws share: closed loop only. */
int ht_lq_check_config(const ht_config* c, const char* who, char* err, size_t errlen) {
  double v;
  if (ht_config_get(c, "control", &v) == HT_OK && v > 0.5) {
    ht_format_error(err, errlen, "controller = %s is a closed-loop law: it needs control = pid, not control = %g", who, v);
    return HT_EINVAL;
  }
  if (ht_config_get(c, "period_s", &v) == HT_OK && !(v >= HT_LQ_PERIOD_MIN_S)) {
    ht_format_error(err, errlen, "controller = %s: period_s = %g s: expected >= %g s for a model-based law (its design runs the plant to rest at that period)", who, v, HT_LQ_PERIOD_MIN_S);
    return HT_EINVAL;
  }
  return HT_OK;
}

/* The preview's gains of q (lqi_preview_s > 0) from its augmented model and
 * its Riccati solution X and gain K: Kr, the closed form's sums and the sum
 * of the heater power's gains. */
static int lqi_preview_design(const ht_config* c, lqi* q, const double* Az, const double* Bz, const double* K,
                              const double* X, char* err, size_t errlen) {
  double w = 0;
  ht_config_get(c, "lqi_preview_s", &w);
  const double steps = floor(w / q->m.h + 0.5);
  if (!(steps >= 1)) return HT_OK;
  if (steps > HT_LQI_PREVIEW_MAX_STEPS) {
    ht_format_error(err, errlen, "controller = lqi: lqi_preview_s = %g s at period_s = %g s is %.0f steps: expected at most %d",
                    w, q->m.h, steps, HT_LQI_PREVIEW_MAX_STEPS);
    return HT_EINVAL;
  }
  const int P = (int)steps;
  double Bqz[HT_LQ_MAXZ] = {0};
  for (int i = 0; i < q->m.nx; ++i) Bqz[i] = q->m.Bqd[i];
  q->Kr = ht_lq_zeros(HT_LQ_NU * (P + 1));
  double* Kq = ht_lq_zeros(HT_LQ_NU * P);
  int rc = q->Kr && Kq ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_lqi_preview_gains(&q->m, q->m.h, Az, Bz, Bqz, K, X, P, q->Kr, Kq);
  if (rc == HT_OK) {
    q->P = P;
    const double om = q->m.T_per > 0 ? 2.0 * 3.14159265358979323846 / q->m.T_per : 0.0;
    for (int k = 0; k < HT_LQ_NU; ++k) q->Cc[k] = q->Cs[k] = 0.0;
    for (int j = 0; j <= P; ++j)
      for (int k = 0; k < HT_LQ_NU; ++k) {
        q->Cc[k] += q->Kr[j * HT_LQ_NU + k] * cos(om * j * q->m.h);
        q->Cs[k] += q->Kr[j * HT_LQ_NU + k] * sin(om * j * q->m.h);
      }
    for (int k = 0; k < HT_LQ_NU; ++k) {
      q->KqS[k] = 0.0;
      for (int j = 0; j < P; ++j) q->KqS[k] += Kq[j * HT_LQ_NU + k];
    }
  } else if (rc == HT_ESOLVER) {
    ht_format_error(err, errlen, "controller = lqi: the preview's gains: R + B'XB is not positive definite");
  }
  free(Kq);
  return rc;
}

/* The model and the gain of c at its base inputs into q. */
static int lqi_design(const ht_config* c, lqi* q, char* err, size_t errlen) {
  int rc = ht_lq_model_build(c, "lqi", q->sc.design, &q->m, err, errlen);
  if (rc != HT_OK) return rc;
  const int n = q->m.nx, nz = ht_lq_nz(&q->m);
  double *Az = ht_lq_zeros(nz * nz), *Bz = ht_lq_zeros(nz * HT_LQ_NU), *K = ht_lq_zeros(HT_LQ_NU * nz);
  double* X = ht_lq_zeros(nz * nz);
  q->Kx = ht_lq_zeros(HT_LQ_NU * n);
  rc = (Az && Bz && K && X && q->Kx) ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) {
    ht_lq_augment(&q->m, q->m.h, q->m.Ad, q->m.Bd, Az, Bz);
    if (ht_lq_gain(&q->m, Az, Bz, K, X)) {
      ht_format_error(err, errlen, "lqi: the control Riccati equation did not converge");
      rc = HT_ESOLVER;
    }
  }
  if (rc == HT_OK)
    for (int k = 0; k < HT_LQ_NU; ++k) {
      for (int j = 0; j < n; ++j) q->Kx[k * n + j] = K[k * nz + j];
      q->Ki[k] = K[k * nz + n];
      q->Ki[HT_LQ_NU + k] = nz == n + 2 ? K[k * nz + n + 1] : 0.0;
    }
  if (rc == HT_OK) {
    ht_controller_params p;
    ht_bench_controller_params(c, &p);
    const double kt = p.K_f_fan * p.K_I * p.error_scale * (q->m.poppet ? q->m.u_full : 1.0);
    q->kt = q->m.dur[0] < 0 ? kt : -kt; /* dur has the sign of the fan's steady gain */
  }
  if (rc == HT_OK) rc = lqi_preview_design(c, q, Az, Bz, K, X, err, errlen);
  free(X);
  free(Az);
  free(Bz);
  free(K);
  return rc;
}

/* One point's law (ht_lq_sched_design): the design at its inputs ci. */
static void* lqi_point(const ht_config* c, const ht_config* ci, const void* base, char* err,
                       size_t errlen, int* rc) {
  (void)c;
  const lqi* q = base;
  lqi* p = calloc(1, sizeof *p);
  if (!p) {
    *rc = HT_ENOMEM;
    return NULL;
  }
  p->sc = q->sc;
  p->sc.nq = p->sc.nv = 1;
  *rc = lqi_design(ci, p, err, errlen);
  p->m.qs = &q->sc.qs, p->m.Q_base = q->sc.Q_base;
  return p;
}

int ht_lqi_create(const ht_config* c, ht_controller* out, char* err, size_t errlen) {
  return ht_lqi_create_opts(c, NULL, out, err, errlen);
}

int ht_lqi_create_opts(const ht_config* c, const ht_design_options* o, ht_controller* out, char* err,
                       size_t errlen) {
  if (!c || !out) return HT_EINVAL;
  if (err && errlen) err[0] = '\0';
  int rc = ht_lq_check_config(c, "lqi", err, errlen);
  if (rc != HT_OK) return rc;
  /* designed on o's design configuration (NULL: on c) */
  ht_config* dc = NULL;
  rc = ht_lq_design_config(c, o, &dc, err, errlen);
  if (rc != HT_OK) return rc;
  const ht_config* cd = dc ? dc : c;
  lqi* q = calloc(1, sizeof *q);
  if (!q) {
    ht_config_free(&dc);
    return HT_ENOMEM;
  }
  rc = ht_lq_sched_init(cd, "lqi", &q->sc, err, errlen);
  q->sc.design = o;
  if (rc == HT_OK) rc = lqi_design(cd, q, err, errlen);
  if (rc == HT_OK) q->m.qs = &q->sc.qs, q->m.Q_base = q->sc.Q_base;
  const int np = ht_lq_sched_points(&q->sc);
  if (rc == HT_OK && np > 1) {
    /* one design per point of the grid, each at its inputs */
    q->pt = calloc((size_t)np, sizeof *q->pt);
    rc = q->pt ? ht_lq_sched_design(cd, &q->sc, "lqi", q, q->pt, lqi_point, lqi_free, err, errlen)
               : HT_ENOMEM;
  }
  /* the run's heater power and schedules on a law designed elsewhere */
  if (rc == HT_OK && dc) rc = ht_lq_bind_run(&q->m, &q->sc, c, err, errlen);
  if (rc == HT_OK && dc && q->pt)
    for (int i = 0; i < np; ++i) ((lqi*)q->pt[i])->m.Q_base = q->sc.Q_base;
  ht_config_free(&dc);
  q->sc.design = NULL;
  if (q->pt)
    for (int i = 0; i < np; ++i)
      if (q->pt[i]) ((lqi*)q->pt[i])->sc.design = NULL;
  if (rc != HT_OK) {
    lqi_free(q);
    return rc;
  }
  out->content = q;
  out->ops = &k_lqi_ops;
  return HT_OK;
}

/* ---- inspection (lqi.h) ---- */
static const lqi* lqi_of(const ht_controller* c) {
  return c && c->ops == &k_lqi_ops ? c->content : NULL;
}

const struct ht_lq_model* ht_lqi_model(const ht_controller* c, const double** Kx, const double** Ki) {
  const lqi* q = lqi_of(c);
  if (!q) return NULL;
  if (Kx) *Kx = q->Kx;
  if (Ki) *Ki = q->Ki;
  return &q->m;
}

int ht_lqi_preview(const ht_controller* c, double t, double* shift, int* P, const double** Kr,
                   const double** KqS) {
  const lqi* q = lqi_of(c);
  if (!q) return HT_EINVAL;
  if (shift) preview_shift(q, t, shift);
  if (P) *P = q->P;
  if (Kr) *Kr = q->Kr;
  if (KqS) *KqS = q->KqS;
  return HT_OK;
}

int ht_lqi_points(const ht_controller* c) {
  const lqi* q = lqi_of(c);
  return q ? ht_lq_sched_points(&q->sc) : 0;
}

int ht_lqi_point(const ht_controller* c, int i, ht_lqi_point_info* p) {
  const lqi* q = lqi_of(c);
  if (!q || !p || i < 0 || i >= ht_lq_sched_points(&q->sc)) return HT_EINVAL;
  const lqi* d = q->pt ? q->pt[i] : q;
  p->nx = d->m.nx;
  p->Q_in_W = q->sc.Qg[i / q->sc.nv];
  p->v_ram_ms = q->sc.vg[i % q->sc.nv];
  p->Kx = d->Kx;
  p->Ki[0] = d->Ki[0];
  p->Ki[1] = d->Ki[1];
  p->u0[0] = d->m.u0[0];
  p->u0[1] = d->m.u0[1];
  p->x0 = d->m.x0;
  p->L = d->m.L;
  p->Cm = d->m.Cm;
  p->base = i == q->sc.base;
  p->own = i == q->sc.base || d != q;
  return HT_OK;
}

int ht_scenario_controller_create(const ht_config* c, ht_controller* out, char* err, size_t errlen) {
  return ht_scenario_controller_design(c, NULL, out, err, errlen);
}

int ht_scenario_controller_design(const ht_config* c, const ht_design_options* o,
                                  ht_controller* out, char* err, size_t errlen) {
  double v = 0;
  if (c && ht_config_get(c, "controller", &v) == HT_OK && v > 1.5) return ht_mpc_create_opts(c, o, out, err, errlen);
  if (c && v > 0.5) return ht_lqi_create_opts(c, o, out, err, errlen);
  const int rc = ht_bench_controller_create(c, out);
  if (rc) ht_format_error(err, errlen, "the scenario's controller parameters make no control law");
  return rc;
}

int ht_scenario_build(ht_world* w, const ht_config* c, const ht_io* io, const ht_design_options* o,
                      char* err, size_t errlen) {
  if (!w || !c) return HT_EINVAL;
  double mode = 0;
  ht_config_get(c, "control", &mode);
  /* the plant and the controller's parameters are the scenario's; the law
   * goes in once it is designed */
  ht_config* plant = ht_config_clone(c);
  if (!plant) return HT_ENOMEM;
  char e2[256];
  int rc = ht_config_set(plant, "controller", 0.0, e2, sizeof e2);
  if (rc == HT_OK) rc = ht_bench_build(w, plant, io);
  ht_config_free(&plant);
  if (rc != HT_OK) {
    ht_format_error(err, errlen, "building the bench failed: %s", ht_world_errmsg(w));
    return rc;
  }
  /* external takes its commands from outside; otherwise the scenario's law
   * (the design refuses a model-based law in open loop) */
  if (mode > 1.5) return HT_OK;
  ht_controller law = {0};
  rc = ht_scenario_controller_design(c, o, &law, err, errlen);
  if (rc == HT_OK && (rc = ht_world_adopt_controller_(w, &law)) != HT_OK)
    ht_format_error(err, errlen, "%s", ht_world_errmsg(w));
  ht_controller_free(&law);
  if (rc != HT_OK && err && errlen) ht_world_fail_(w, rc, err);
  return rc;
}

int ht_lqi_estimate(const ht_controller* c, const double* x, double* T_engine_K) {
  const lqi* q = lqi_of(c);
  if (!q || !x || !T_engine_K) return HT_EINVAL;
  const ht_lq_model* m = &q->m;
  double v = m->y0[0];
  for (int j = 0; j < m->nx; ++j) v += m->C[j] * x[j];
  for (int k = 0; k < HT_LQ_NU; ++k) v += m->D[k] * (x[ht_lq_off_u(m) + k] - m->u0[k]);
  *T_engine_K = v;
  return HT_OK;
}
