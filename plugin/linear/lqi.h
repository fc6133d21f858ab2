/* lqi.h -- inspection of the LQI law (lqi.c) for tests: its design points.
 * Internal to plugin/linear. */
#ifndef HT_LQI_H
#define HT_LQI_H

#include "hydrotherm/hydrotherm_control.h"

struct ht_lq_model; /* lq.h */

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ht_lqi_point_info {
  int nx;                 /* the linear model's states                     */
  double Q_in_W, v_ram_ms; /* the point's inputs                           */
  int base;               /* 1: the scenario's base inputs                 */
  int own;                /* 1: its own design; 0: the base point's (the
                             reference is not held at its inputs)          */
  const double* Kx;       /* gain on the estimate, 2 x nx (the law's)      */
  double Ki[2];           /* gain on the error integral                    */
  double u0[2];           /* the point's commands                          */
  const double* x0;       /* its states (nx)                               */
  const double* L;        /* its Kalman gain, nx x 4                       */
  const double* Cm;       /* its sensor rows, 4 x nx                       */
} ht_lqi_point_info;

/* The number of design points of an LQI law (1: not scheduled; 0: not an LQI). */
int ht_lqi_points(const ht_controller* c);
/* Point i (iq * n_v + iv on the grid of heater powers x ram-air speeds). */
int ht_lqi_point(const ht_controller* c, int i, ht_lqi_point_info* p);

/* The base point's model and gain of an LQI law (u = u0 - Kx x^ - Ki[0..1] xi
 * - Ki[2..3] xp in deviations; Kx 2 x nx, Ki 4: the error integral's gains on
 * fan and pump, then the pump integral's, 0 unless ht_lq_ni is 2), or NULL if
 * c is not an LQI. */
const struct ht_lq_model* ht_lqi_model(const ht_controller* c, const double** Kx, const double** Ki);

/* LQ preview (lqi_preview_s, lqi.c): the gains of the known future on the
 * command, from the augmented model on a grid of h (Az nz*nz, Bz nz*2, the
 * heater column Bqz nz), the LQ gain K (2*nz) and the Riccati solution X
 * (nz*nz) of m's stage cost, over a window of P >= 1 steps: the command
 * shift is sum_j Kr_j r_j + sum_j Kq_j dQ_j with r_j the reference's
 * deviation at t + j h (j = 0..P; Kr 2*(P+1)) and dQ_j the heater power's
 * less m->Q0_W (j = 0..P-1; Kq 2*P).  HT_OK, HT_EINVAL (P < 1), HT_ESOLVER
 * or HT_ENOMEM. */
int ht_lqi_preview_gains(const struct ht_lq_model* m, double h, const double* Az, const double* Bz,
                         const double* Bqz, const double* K, const double* X, int P, double* Kr,
                         double* Kq);
#define HT_LQI_PREVIEW_MAX_STEPS 200000
/* The base point's preview of an LQI law: its command shift at t (2; 0 with
 * no preview), its steps P, its gains Kr (2*(P+1)) and the sum KqS (2) of
 * its heater gains over the window; any may be NULL. */
int ht_lqi_preview(const ht_controller* c, double t, double* shift, int* P, const double** Kr,
                   const double** KqS);

/* The law's estimate of the true engine temperature held in its state x
 * (between samples: the prediction for the next one), from the base point's
 * model: y0 + C x^ of its T_engine_K row. */
int ht_lqi_estimate(const ht_controller* c, const double* x, double* T_engine_K);

#ifdef __cplusplus
}
#endif
#endif
