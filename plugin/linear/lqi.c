/* lqi.c -- the LQI control law (hydrotherm_control.h; issue 11).
 *
 * Design (ht_lqi_create) on the shared linear model of lq.c (operating point,
 * linearization, ZOH at the controller period h, Kalman filter, reference
 * feedforward): the state augmented with xi, xi+ = xi + h (T_e - T_ref)
 * (ht_lq_augment), the gain of the stage cost of lq.c (ht_lq_gain: tracking
 * error, integral, linearized hydraulic power, commands; keys lq_weight_*).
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
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "hydrotherm/hydrotherm_bench.h"
#include "ht_base.h"
#include "lq.h"

typedef struct lqi {
  ht_lq_model m;
  double *Kx, Ki[HT_LQ_NU]; /* 2*nx, 2 */
} lqi;
_Static_assert(offsetof(lqi, m) == 0, "ht_lq_law_event and _next_event take the content as its model");

/* ---- the law ---- */
static int lqi_state_size(const void* content) {
  const lqi* q = content;
  return q->m.nx + 1 + HT_LQ_NU + q->m.inner_n;
}

static void lqi_reset(const void* content, double* x) {
  const lqi* q = content;
  ht_lq_reset(&q->m, x);
}

static int lqi_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  const lqi* q = content;
  const ht_lq_model* m = &q->m;
  const int n = m->nx;
  /* the built-in law: the heater power it asks for */
  double* xin = x + n + 1 + HT_LQ_NU;
  int rc = ht_lq_inner_before(m, xin, t, s, a);
  if (rc < 0) return rc;
  double* xh = x;
  double* xi = x + n;
  double* up = x + n + 1;
  double xc[HT_LQ_MAXX];
  ht_lq_correct(m, xh, up, s, xc);
  const double ref = ht_lq_reference(m, t), dr = ref - m->T_off, e = s->T_engine_K - ref;
  double u[HT_LQ_NU];
  int clamped = 0;
  for (int k = 0; k < HT_LQ_NU; ++k) {
    double v = m->u0[k] + m->dur[k] * dr - q->Ki[k] * xi[0];
    for (int j = 0; j < n; ++j) v -= q->Kx[k * n + j] * (xc[j] - m->dxr[j] * dr);
    const double want = v;
    if (!(v >= m->u_lo[k])) v = m->u_lo[k];
    if (v > m->u_hi[k]) v = m->u_hi[k];
    /* the integrator winds a clamped command further when -Ki e pushes past */
    if (v != want && (-q->Ki[k] * e) * (want - v) > 0) clamped = 1;
    u[k] = v;
  }
  return ht_lq_finish(m, x, xc, e, clamped, u, t, a);
}

static void lqi_free(void* content) {
  lqi* q = content;
  if (!q) return;
  free(q->Kx);
  ht_lq_model_free(&q->m);
  free(q);
}

static const ht_controller_ops k_lqi_ops = {"lqi", lqi_state_size, lqi_reset, lqi_step, ht_lq_law_next_event, ht_lq_law_event, lqi_free};

/* The refusals both model-based laws share: closed loop only. */
int ht_lq_check_config(const ht_config* c, const char* who, char* err, size_t errlen) {
  double v;
  if (ht_config_get(c, "control", &v) == HT_OK && v > 0.5) {
    ht_format_error(err, errlen, "controller = %s is a closed-loop law: it needs control = pid, not control = %g", who, v);
    return HT_EINVAL;
  }
  return HT_OK;
}

int ht_lqi_create(const ht_config* c, ht_controller* out, char* err, size_t errlen) {
  if (!c || !out) return HT_EINVAL;
  if (err && errlen) err[0] = '\0';
  int rc = ht_lq_check_config(c, "lqi", err, errlen);
  if (rc != HT_OK) return rc;
  lqi* q = calloc(1, sizeof *q);
  if (!q) return HT_ENOMEM;
  rc = ht_lq_model_build(c, "lqi", &q->m, err, errlen);
  if (rc != HT_OK) {
    free(q);
    return rc;
  }
  const int n = q->m.nx, nz = n + 1;
  double *Az = ht_lq_zeros(nz * nz), *Bz = ht_lq_zeros(nz * HT_LQ_NU), *K = ht_lq_zeros(HT_LQ_NU * nz);
  q->Kx = ht_lq_zeros(HT_LQ_NU * n);
  rc = (Az && Bz && K && q->Kx) ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) {
    ht_lq_augment(&q->m, q->m.h, q->m.Ad, q->m.Bd, Az, Bz);
    if (ht_lq_gain(&q->m, Az, Bz, K, NULL)) {
      ht_format_error(err, errlen, "lqi: the control Riccati equation did not converge");
      rc = HT_ESOLVER;
    }
  }
  if (rc == HT_OK)
    for (int k = 0; k < HT_LQ_NU; ++k) {
      for (int j = 0; j < n; ++j) q->Kx[k * n + j] = K[k * nz + j];
      q->Ki[k] = K[k * nz + n];
    }
  free(Az);
  free(Bz);
  free(K);
  if (rc != HT_OK) {
    lqi_free(q);
    return rc;
  }
  out->content = q;
  out->ops = &k_lqi_ops;
  return HT_OK;
}

int ht_scenario_controller_create(const ht_config* c, ht_controller* out, char* err, size_t errlen) {
  double v = 0;
  if (c && ht_config_get(c, "controller", &v) == HT_OK && v > 1.5) return ht_mpc_create(c, out, err, errlen);
  if (c && v > 0.5) return ht_lqi_create(c, out, err, errlen);
  const int rc = ht_bench_controller_create(c, out);
  if (rc) ht_format_error(err, errlen, "the scenario's controller parameters make no control law");
  return rc;
}
