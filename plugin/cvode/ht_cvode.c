/* ht_cvode.c -- CVODE (SUNDIALS 6) behind plain C arrays; see ht_cvode.h. */
#include "ht_cvode.h"

#include <cvode/cvode.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

struct ht_cv {
  SUNContext ctx;
  void* mem;
  N_Vector y, atol, scratch;
  SUNMatrix A;
  SUNLinearSolver LS;
  int n;
  ht_cv_rhs_fn f;
  void* user;
  ht_cv_stats before; /* counters of the runs before the last CVodeReInit */
  char msg[512];
};

static int rhs_tramp(sunrealtype t, N_Vector y, N_Vector ydot, void* ud) {
  ht_cv* cv = (ht_cv*)ud;
  return cv->f(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), cv->user);
}

static void err_handler(int code, const char* module, const char* function, char* msg, void* ud) {
  ht_cv* cv = (ht_cv*)ud;
  snprintf(cv->msg, sizeof cv->msg, "%s/%s (%d): %s", module, function, code, msg);
}

void ht_cv_free(ht_cv** pcv) {
  if (!pcv || !*pcv) return;
  ht_cv* cv = *pcv;
  if (cv->mem) CVodeFree(&cv->mem);
  if (cv->LS) SUNLinSolFree(cv->LS);
  if (cv->A) SUNMatDestroy(cv->A);
  if (cv->y) N_VDestroy(cv->y);
  if (cv->atol) N_VDestroy(cv->atol);
  if (cv->scratch) N_VDestroy(cv->scratch);
  if (cv->ctx) SUNContext_Free(&cv->ctx);
  free(cv);
  *pcv = NULL;
}

ht_cv* ht_cv_create(int n, double t0, const double* y0, ht_cv_rhs_fn f, void* user, double rtol,
                    const double* atol, char* err, size_t errlen) {
  ht_cv* cv = calloc(1, sizeof *cv);
  if (!cv) {
    if (err) snprintf(err, errlen, "out of memory");
    return NULL;
  }
  cv->n = n;
  cv->f = f;
  cv->user = user;
  const char* what = "SUNContext_Create";
  if (SUNContext_Create(NULL, &cv->ctx)) goto fail;
  what = "N_VNew_Serial";
  cv->y = N_VNew_Serial(n, cv->ctx);
  cv->atol = N_VNew_Serial(n, cv->ctx);
  cv->scratch = N_VNew_Serial(n, cv->ctx);
  if (!cv->y || !cv->atol || !cv->scratch) goto fail;
  memcpy(N_VGetArrayPointer(cv->y), y0, sizeof(double) * (size_t)n);
  memcpy(N_VGetArrayPointer(cv->atol), atol, sizeof(double) * (size_t)n);
  what = "CVodeCreate";
  cv->mem = CVodeCreate(CV_BDF, cv->ctx);
  if (!cv->mem) goto fail;
  CVodeSetErrHandlerFn(cv->mem, err_handler, cv);
  what = "CVodeInit";
  if (CVodeInit(cv->mem, rhs_tramp, t0, cv->y)) goto fail;
  what = "CVodeSVtolerances";
  if (CVodeSVtolerances(cv->mem, rtol, cv->atol)) goto fail;
  if (CVodeSetUserData(cv->mem, cv)) goto fail;
  what = "SUNDenseMatrix";
  cv->A = SUNDenseMatrix(n, n, cv->ctx);
  if (!cv->A) goto fail;
  what = "SUNLinSol_Dense";
  cv->LS = SUNLinSol_Dense(cv->y, cv->A, cv->ctx);
  if (!cv->LS) goto fail;
  what = "CVodeSetLinearSolver";
  if (CVodeSetLinearSolver(cv->mem, cv->LS, cv->A)) goto fail;
  CVodeSetMaxNumSteps(cv->mem, 100000);
  return cv;
fail:
  if (err) snprintf(err, errlen, "CVODE set-up failed in %s%s%s", what, cv->msg[0] ? ": " : "", cv->msg);
  ht_cv_free(&cv);
  return NULL;
}

static void raw_stats(const ht_cv* cv, ht_cv_stats* s) {
  memset(s, 0, sizeof *s);
  CVodeGetNumSteps(cv->mem, &s->steps);
  CVodeGetNumRhsEvals(cv->mem, &s->rhs_evals);
  CVodeGetNumLinRhsEvals(cv->mem, &s->rhs_evals_jac);
  CVodeGetNumJacEvals(cv->mem, &s->jac_evals);
  CVodeGetNumErrTestFails(cv->mem, &s->err_test_fails);
  CVodeGetNumNonlinSolvConvFails(cv->mem, &s->nonlin_fails);
  CVodeGetNumNonlinSolvIters(cv->mem, &s->nonlin_iters);
  CVodeGetLastOrder(cv->mem, &s->last_order);
  CVodeGetLastStep(cv->mem, &s->last_step);
}

int ht_cv_reinit(ht_cv* cv, double t0, const double* y0) {
  /* CVodeReInit zeroes the counters: keep what they had */
  ht_cv_stats now;
  raw_stats(cv, &now);
  cv->before.steps += now.steps;
  cv->before.rhs_evals += now.rhs_evals;
  cv->before.rhs_evals_jac += now.rhs_evals_jac;
  cv->before.jac_evals += now.jac_evals;
  cv->before.err_test_fails += now.err_test_fails;
  cv->before.nonlin_fails += now.nonlin_fails;
  cv->before.nonlin_iters += now.nonlin_iters;
  memcpy(N_VGetArrayPointer(cv->y), y0, sizeof(double) * (size_t)cv->n);
  return CVodeReInit(cv->mem, t0, cv->y);
}

int ht_cv_advance(ht_cv* cv, double tstop, double* y) {
  double t = 0.0;
  cv->msg[0] = '\0';
  CVodeSetStopTime(cv->mem, tstop);
  const int flag = CVode(cv->mem, tstop, cv->y, &t, CV_NORMAL);
  memcpy(y, N_VGetArrayPointer(cv->y), sizeof(double) * (size_t)cv->n);
  if (flag < 0) {
    if (!cv->msg[0]) snprintf(cv->msg, sizeof cv->msg, "%s", CVodeGetReturnFlagName(flag));
    return flag;
  }
  return 0;
}

void ht_cv_set_max_step(ht_cv* cv, double hmax) { CVodeSetMaxStep(cv->mem, hmax); }

void ht_cv_set_jac_every(ht_cv* cv, long steps) { CVodeSetJacEvalFrequency(cv->mem, steps); }

void ht_cv_add_counters(ht_cv* cv, const ht_cv_stats* add) {
  cv->before.steps += add->steps;
  cv->before.rhs_evals += add->rhs_evals;
  cv->before.rhs_evals_jac += add->rhs_evals_jac;
  cv->before.jac_evals += add->jac_evals;
  cv->before.err_test_fails += add->err_test_fails;
  cv->before.nonlin_fails += add->nonlin_fails;
  cv->before.nonlin_iters += add->nonlin_iters;
}

void ht_cv_get_stats(const ht_cv* cv, ht_cv_stats* s) {
  raw_stats(cv, s);
  s->steps += cv->before.steps;
  s->rhs_evals += cv->before.rhs_evals;
  s->rhs_evals_jac += cv->before.rhs_evals_jac;
  s->jac_evals += cv->before.jac_evals;
  s->err_test_fails += cv->before.err_test_fails;
  s->nonlin_fails += cv->before.nonlin_fails;
  s->nonlin_iters += cv->before.nonlin_iters;
}

int ht_cv_worst_component(const ht_cv* cv) {
  N_Vector ele = cv->scratch;
  if (CVodeGetEstLocalErrors(cv->mem, ele)) return -1;
  N_Vector w = N_VClone(cv->y);
  if (!w) return -1;
  int worst = -1;
  if (CVodeGetErrWeights(cv->mem, w) == 0) {
    const double* e = N_VGetArrayPointer(ele);
    const double* wt = N_VGetArrayPointer(w);
    double best = -1.0;
    for (int i = 0; i < cv->n; ++i) {
      const double v = fabs(e[i] * wt[i]);
      if (v > best) {
        best = v;
        worst = i;
      }
    }
  }
  N_VDestroy(w);
  return worst;
}

double ht_cv_current_time(const ht_cv* cv) {
  double t = 0.0;
  CVodeGetCurrentTime(cv->mem, &t);
  return t;
}

const char* ht_cv_errmsg(const ht_cv* cv) { return cv->msg; }
