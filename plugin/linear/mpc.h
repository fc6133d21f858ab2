/* mpc.h -- inspection of the MPC law (mpc.c) for tests and benchmarks.
 * Internal to plugin/linear. */
#ifndef HT_MPC_H
#define HT_MPC_H

#include "hydrotherm/hydrotherm_control.h"

struct ht_lq_model; /* lq.h */

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ht_mpc_dims {
  int nz;           /* augmented state: the linear model's states + the integrals (ht_lq_nz) */
  int N;            /* horizon (prediction steps)                                  */
  double step_s;    /* prediction step                                             */
  double lo[2], hi[2]; /* the QP's bounds on the command deviations (fan, pump)   */
  double u0[2];     /* the operating point's commands                              */
  double u_off_V;   /* the fan command when the QP asks for the fan off            */
} ht_mpc_dims;

typedef struct ht_mpc_sample {
  long solve_index; /* prediction steps solved so far - 1 (-1: none yet)          */
  int iterations;   /* active-set iterations of the last solve                    */
  int active;       /* bounds active at the last solution                         */
  int fan_off;      /* 1: the last solve switched the fan off                     */
  double t_solve_s; /* when                                                       */
  double kkt;       /* the last solution's worst KKT violation (recomputed)       */
  double du0[2];    /* its first move (command deviations)                        */
  int point;        /* the design point it was solved at (lq_schedule; 0: one)    */
  int crosses;      /* 1: its horizon crossed a switch to another point's law
                       (the prediction made for that solve)                       */
} ht_mpc_sample;

/* A design point's law on the prediction grid (pointers into the law):
 * z+ = Az z + Bz u + Bqz (Q_in - Q0_W) - step_s e_nx (T_ref - T_off), the
 * stage residuals Sz z + Su u - se (T_ref - T_off), the terminal cost
 * |Rx z|^2, z = [x - x0; the integrals], u = command - u0. */
typedef struct ht_mpc_grid {
  int nx, nz;
  double step_s, Q0_W, T_off;
  const double *Az, *Bz, *Bqz;  /* nz x nz, nz x 2, nz          */
  const double *Sz, *Su, *se;   /* 6 x nz, 6 x 2, 6             */
  const double* Rx;             /* nz x nz                      */
  const double *x0, *u0;        /* nx, 2                        */
  const double *lo, *hi;        /* the bounds on u (2 each)     */
} ht_mpc_grid;

/* 1 if c is an MPC law. */
int ht_mpc_is(const ht_controller* c);
int ht_mpc_get_dims(const ht_controller* c, ht_mpc_dims* d);
/* The last solve held in the law's state x, its KKT conditions recomputed
 * from the stored initial state and time. */
int ht_mpc_inspect(const ht_controller* c, const double* x, ht_mpc_sample* s);
/* The QP's first move from augmented state z0 (deviations) at time t: with
 * the bounds (constrained = 1) or without; the preview as the law has it
 * (scheduled: z0 about the point at t, its nz; a later step's point with the
 * pump's integral where that one has none takes it as 0). */
int ht_mpc_first_move(const ht_controller* c, const double* z0, double t, int constrained, double* du);
/* The prediction of the QP of a solve at t from z0 (the coordinates of the
 * point at t, its nz) and the pump's integral xp (used by steps on a point
 * with one when the point at t has none): r = M U + rho, the stage
 * residuals of the N steps and the terminal cost's rows, for the commands U
 * (2 N, about the point at t's u0); *nrow their count, *crosses 1 when the
 * horizon crosses a switch to another point's law.  force: the prediction
 * made per solve even without a switch (else the design's M).  r holds
 * 6 N + nz values at most. */
int ht_mpc_prediction(const ht_controller* c, const double* z0, double xp, double t, const double* U,
                      int force, double* r, int* nrow, int* crosses);
/* Point i's law on the grid (lq_schedule; the base point's where it has no
 * design of its own). */
int ht_mpc_grid_model(const ht_controller* c, int i, ht_mpc_grid* g);
/* The base point's model of an MPC law (its estimator's), or NULL. */
const struct ht_lq_model* ht_mpc_model(const ht_controller* c);
/* The unconstrained LQ gain on the MPC's prediction grid (2 x nz): u = -K z. */
int ht_mpc_lq_gain(const ht_controller* c, double* K);
/* Design points (lq_schedule = 1; 1: one, 0: not an MPC); point i's inputs,
 * whether it has its own design (0: the base point's, the reference not held
 * at its inputs), dims, LQ gain on the grid (2 x nz) and its QP's Hessian
 * (nv x nv, nv = 2 N).  Any output may be NULL. */
int ht_mpc_points(const ht_controller* c);
int ht_mpc_point(const ht_controller* c, int i, double* Q_in_W, double* v_ram_ms, int* own, ht_mpc_dims* d,
                 const double** K, const double** H);

#ifdef __cplusplus
}
#endif
#endif
