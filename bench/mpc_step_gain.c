/* mpc_step_gain.c -- how well a scheduled MPC's point model predicts the
 * plant from the state a run has at a time t0 (e.g. just after a schedule
 * switch, far from that point's operating point): the engine temperature's
 * response to a step of each command.
 *
 * Runs the scenario with controller = mpc to t0, then holds the commands at
 * (u_fan, u_pump) from t0 on, three times: as given, the pump du lower, the
 * fan du lower; the plant's response to a step is the difference of two
 * runs.  The model's is the MPC's prediction of the same step (the
 * difference of two predictions, M dU: independent of the state) from
 * t0 (the point at t0, after a switch at t0 the new one): ht_mpc_prediction.
 * Prints both every other prediction step over 30 steps, and the error
 * T_e - T_ref of the run with the commands as given.
 *   usage: ht_mpc_step_gain FILE.yaml T0 U_FAN U_PUMP DU [KEY=VALUE ...]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_control.h"
#include "mpc.h"

typedef struct holder {
  ht_controller mpc;
  double t0, u[2];
} holder;
static int hd_size(const void* c) { const holder* k = c; return k->mpc.ops->state_size(k->mpc.content); }
static void hd_reset(const void* c, double* x) { const holder* k = c; k->mpc.ops->reset(k->mpc.content, x); }
static int hd_step(const void* c, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  const holder* k = c;
  const int rc = k->mpc.ops->step(k->mpc.content, x, t, s, a); /* its heater power, its state */
  if (t >= k->t0 - 1e-9) a->u_fan_V = k->u[0], a->u_pump_V = k->u[1];
  return rc;
}
/* the law's events (poppet valves: the PWM edges) and its reference, as the law has them */
static double hd_next_event(const void* c, const double* x, double t) {
  const holder* k = c;
  return k->mpc.ops->next_event ? k->mpc.ops->next_event(k->mpc.content, x, t) : INFINITY;
}
static void hd_event(const void* c, double* x, double t, ht_actuators* a) {
  const holder* k = c;
  if (k->mpc.ops->event) k->mpc.ops->event(k->mpc.content, x, t, a);
}
static double hd_reference(const void* c, const double* x, double t) {
  const holder* k = c;
  return k->mpc.ops->reference ? k->mpc.ops->reference(k->mpc.content, x, t) : NAN;
}
static const ht_controller_ops k_hd_ops = {.name = "mpc-hold", .state_size = hd_size, .reset = hd_reset,
                                           .step = hd_step, .next_event = hd_next_event, .event = hd_event,
                                           .reference = hd_reference};

enum { NT = 31 }; /* samples of the response, one prediction step apart */

static ht_config* config(int argc, char** argv) {
  ht_config* c = ht_config_create();
  char err[512] = "";
  int ok = ht_config_load_yaml(c, argv[1], err, sizeof err) == HT_OK &&
           ht_config_set_arg(c, "controller=mpc", err, sizeof err) == HT_OK;
  for (int i = 6; ok && i < argc; ++i) ok = ht_config_set_arg(c, argv[i], err, sizeof err) == HT_OK;
  if (!ok) {
    fprintf(stderr, "ht_mpc_step_gain: %s\n", err);
    exit(2);
  }
  return c;
}

static void held_run(int argc, char** argv, double t0, double uf, double up, double* Te, double* e) {
  ht_config* c = config(argc, argv);
  char err[512] = "";
  holder k = {.t0 = t0, .u = {uf, up}};
  if (ht_mpc_create(c, &k.mpc, err, sizeof err) != HT_OK) {
    fprintf(stderr, "ht_mpc_step_gain: %s\n", err);
    exit(1);
  }
  ht_controller law = {&k, &k_hd_ops};
  ht_mpc_dims d;
  ht_mpc_get_dims(&k.mpc, &d);
  ht_world* w = ht_world_create();
  if (ht_bench_build(w, c, NULL) || ht_world_set_controller(w, &law) || ht_world_init(w, NULL)) {
    fprintf(stderr, "ht_mpc_step_gain: %s\n", ht_world_errmsg(w));
    exit(1);
  }
  for (int i = 0; i < NT; ++i) {
    double ref = NAN;
    if (ht_world_run(w, t0 + d.step_s * i, NULL, NULL) != HT_OK || ht_world_get(w, "T_engine_K", &Te[i]) != HT_OK ||
        ht_world_get(w, "T_ref_K", &ref) != HT_OK) {
      fprintf(stderr, "ht_mpc_step_gain: %s\n", ht_world_errmsg(w));
      exit(1);
    }
    if (e) e[i] = Te[i] - ref;
  }
  ht_world_free(&w);
  ht_controller_free(&k.mpc);
  ht_config_free(&c);
}

int main(int argc, char** argv) {
  if (argc < 6) {
    fprintf(stderr, "usage: ht_mpc_step_gain FILE.yaml T0 U_FAN U_PUMP DU [KEY=VALUE ...]\n");
    return 2;
  }
  const double t0 = atof(argv[2]), uf = atof(argv[3]), up = atof(argv[4]), du = atof(argv[5]);
  double a[NT], b[NT], f[NT], e[NT];
  held_run(argc, argv, t0, uf, up, a, e);
  held_run(argc, argv, t0, uf, up - du, b, NULL);
  held_run(argc, argv, t0, uf - du, up, f, NULL);
  ht_config* c = config(argc, argv);
  char err[512] = "";
  ht_controller law = {0};
  if (ht_mpc_create(c, &law, err, sizeof err) != HT_OK) {
    fprintf(stderr, "ht_mpc_step_gain: %s\n", err);
    return 1;
  }
  double we = 0.05;
  ht_config_get(c, "lq_weight_e_K", &we);
  ht_mpc_dims d;
  ht_mpc_get_dims(&law, &d);
  const int nv = 2 * d.N;
  double* U = calloc((size_t)nv, sizeof(double));
  double* r = malloc(sizeof(double) * (size_t)(3 * (6 * d.N + 64)));
  if (!U || !r) return 1;
  double z0[64] = {0};
  double *r0 = r, *rp = r + 6 * d.N + 64, *rf = rp + 6 * d.N + 64;
  ht_mpc_prediction(&law, z0, 0.0, t0, U, 0, r0, NULL, NULL);
  for (int k = 0; k < d.N; ++k) U[2 * k + 1] = -du;
  ht_mpc_prediction(&law, z0, 0.0, t0, U, 0, rp, NULL, NULL);
  for (int k = 0; k < d.N; ++k) U[2 * k + 1] = 0.0, U[2 * k] = -du;
  ht_mpc_prediction(&law, z0, 0.0, t0, U, 0, rf, NULL, NULL);
  printf("%s from t0 = %g s, commands held at %g V (fan), %g V (pump); T_e's response (K) to a step of -%g V:\n",
         argv[1], t0, uf, up, du);
  printf("  t - t0   pump: plant  model   fan: plant  model   T_e - T_ref held\n");
  for (int i = 2; i < NT && i < d.N; i += 2) /* step i of the prediction: the error at t0 + i step_s */
    printf("  %5.0f s   %+.4f %+.4f   %+.4f %+.4f   %+.4f\n", d.step_s * i, b[i] - a[i], we * (rp[6 * i] - r0[6 * i]),
           f[i] - a[i], we * (rf[6 * i] - r0[6 * i]), e[i]);
  free(U);
  free(r);
  ht_controller_free(&law);
  ht_config_free(&c);
  return 0;
}
