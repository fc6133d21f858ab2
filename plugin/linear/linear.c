/* linear.c -- the linear model of a world's plant (hydrotherm_linear.h).
 *
 * Jacobians by central differences of ht_world_eval_ (the realize path of the
 * Simbody system: the equations the integrator integrates).  The step of state
 * i is h_i = 1e-5 max(|x_i|, s_i), s_i a floor of its kind (1 K, 1 rad/s, 1e4
 * Pa, 1e-5 m, 1e-2 for a dimensionless opening); the truncation error of a
 * central difference is O(h^2) of the curvature, the rounding error about
 * 1e-16 |f| / h.  Inputs use 1e-5 max(|u|, s) likewise (0.1 V, 100 W, 0.1 m/s, 1 K).
 * Eigenvalues: LAPACK dgeev (right eigenvectors); frequency response: zgesv.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_linear.h"

#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ht_base.h"
#include "hydrotherm/hydrotherm_files.h"
#include "world_internal.h"
#ifdef HT_HAVE_MATIO
#include <matio.h>
#include <stdio.h>
#include <unistd.h>
#endif
#include <lapacke.h> /* LAPACK through its C interface (liblapacke) */


/* Unit and scale floor of a state from its name. */
static const char* state_kind(const char* name, double* floor) {
  if (strstr(name, "angle")) { *floor = 1.0; return "rad"; }
  if (strstr(name, "energy")) { *floor = 1.0; return "J"; }
  if (strstr(name, "speed") || strstr(name, "velocity") || strstr(name, "rate")) {
    *floor = 1.0;
    return "rad/s";
  }
  if (strstr(name, "temperature")) { *floor = 1.0; return "K"; }
  if (strstr(name, "pressure")) { *floor = 1e4; return "Pa"; }
  if (strstr(name, "spool") || strstr(name, "position")) { *floor = 1e-5; return "m"; }
  if (strstr(name, "current")) { *floor = 1e-3; return "A"; }
  *floor = 1e-2;
  return "-";
}

static const char* const k_in_units[HT_LIN_NINPUTS] = {"V", "V", "W", "m/s", "K"};
static const double k_in_floor[HT_LIN_NINPUTS] = {0.1, 0.1, 100.0, 0.1, 1.0};
/* The default outputs by role: the signals of the engine's and the radiator's
 * temperatures and of the fan's and the pump's speeds. */
static const struct {
  ht_sensor_kind kind;
  ht_role role;
} k_default_outputs[] = {{HT_SENSOR_TEMPERATURE, HT_ROLE_ENGINE},
                         {HT_SENSOR_TEMPERATURE, HT_ROLE_RADIATOR},
                         {HT_SENSOR_SPEED, HT_ROLE_FAN},
                         {HT_SENSOR_SPEED, HT_ROLE_PUMP}};

static char* dupstr(const char* s) {
  const size_t n = strlen(s) + 1;
  char* d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

static void free_names(char** v, int n) {
  if (!v) return;
  for (int i = 0; i < n; ++i) free(v[i]);
  free(v);
}

void ht_linear_free(ht_linear* l) {
  if (!l) return;
  free(l->A); free(l->B); free(l->C); free(l->D);
  free_names(l->states, l->nx);
  free(l->state_units);
  free_names(l->inputs, l->nu);
  free(l->input_units);
  free_names(l->outputs, l->ny);
  free_names(l->output_units, l->ny);
  free(l->x0); free(l->u0); free(l->y0); free(l->xdot0); free(l->hstep);
  free(l->eig_re); free(l->eig_im); free(l->eig_state);
  memset(l, 0, sizeof *l);
}

static int name_index(char* const* v, int n, const char* name) {
  for (int i = 0; i < n; ++i)
    if (!strcmp(v[i], name)) return i;
  return -1;
}
int ht_linear_input_index(const ht_linear* l, const char* name) { return name_index(l->inputs, l->nu, name); }
int ht_linear_output_index(const ht_linear* l, const char* name) { return name_index(l->outputs, l->ny, name); }
int ht_linear_state_index(const ht_linear* l, const char* name) { return name_index(l->states, l->nx, name); }

/* Eigenvalues and the dominant state of each (largest |v_i| / scale_i). */
static int eigen(ht_linear* l) {
  const int n = l->nx;
  if (n == 0) return HT_OK;
  double* a = malloc(sizeof(double) * (size_t)n * (size_t)n);
  double* vr = malloc(sizeof(double) * (size_t)n * (size_t)n);
  int lwork = 8 * n + 64, info = 0;
  double* work = malloc(sizeof(double) * (size_t)lwork);
  if (!a || !vr || !work) {
    free(a); free(vr); free(work);
    return HT_ENOMEM;
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a[j * n + i] = l->A[i * n + j]; /* column-major */
  double dummy = 0.0;
  /* the _work form: LAPACK's own routine on column-major data, with this
   * workspace (no query, no transposition) */
  info = LAPACKE_dgeev_work(LAPACK_COL_MAJOR, 'N', 'V', n, a, n, l->eig_re, l->eig_im, &dummy, 1, vr, n,
                            work, lwork);
  if (info != 0) {
    free(a); free(vr); free(work);
    return HT_ESOLVER;
  }
  for (int k = 0; k < n; ++k) {
    /* a complex pair occupies columns k (real part) and k+1 (imaginary part) */
    const int kr = (l->eig_im[k] != 0.0 && k > 0 && l->eig_im[k] == -l->eig_im[k - 1]) ? k - 1 : k;
    const int complex_pair = l->eig_im[kr] != 0.0;
    int best = 0;
    double bv = -1.0;
    for (int i = 0; i < n; ++i) {
      const double re = vr[kr * n + i], im = complex_pair ? vr[(kr + 1) * n + i] : 0.0;
      const double sc = fmax(fabs(l->x0[i]), l->hstep[i] / 1e-5);
      const double v = hypot(re, im) / sc;
      if (v > bv) {
        bv = v;
        best = i;
      }
    }
    l->eig_state[k] = best;
  }
  free(a); free(vr); free(work);
  return HT_OK;
}

int ht_linearize(ht_world* w, const char* const* inputs, int ninputs, const char* const* outputs,
                 int noutputs, ht_linear* L, char* err, size_t errlen) {
  memset(L, 0, sizeof *L);
  const int n = ht_world_state_size_(w);
  if (n <= 0) {
    ht_format_error(err, errlen, "the world is not initialized (or not a CVODE world)");
    return HT_ESTATE;
  }
  static const char* const def_in[] = {"u_fan_V", "u_pump_V", "Q_in_W", "v_ram_ms"};
  if (!inputs || ninputs <= 0) {
    inputs = def_in;
    ninputs = 4;
  }
  const char* def_out[4];
  if (!outputs || noutputs <= 0) {
    for (int k = 0; k < 4; ++k) {
      const int id = ht_world_sensor_role(w, k_default_outputs[k].kind, k_default_outputs[k].role);
      def_out[k] = ht_world_signal_name(w, ht_world_sensor_signal(w, id));
      if (!def_out[k]) {
        ht_format_error(err, errlen, "default outputs: no %s %s bound (ht_world_bind_*)",
                        k < 2 ? (k ? "radiator" : "engine") : (k == 2 ? "fan" : "pump"), k < 2 ? "node" : "rotor");
        return HT_ENOTFOUND;
      }
    }
    outputs = def_out;
    noutputs = 4;
  }
  int in_idx[HT_LIN_NINPUTS];
  if (ninputs > HT_LIN_NINPUTS) {
    ht_format_error(err, errlen, "at most %d inputs", HT_LIN_NINPUTS);
    return HT_EINVAL;
  }
  for (int k = 0; k < ninputs; ++k) {
    in_idx[k] = -1;
    for (int i = 0; i < HT_LIN_NINPUTS; ++i)
      if (!strcmp(inputs[k], ht_lin_input_name_(i))) in_idx[k] = i;
    if (in_idx[k] < 0) {
      ht_format_error(err, errlen, "input '%s': expected u_fan_V, u_pump_V, Q_in_W, v_ram_ms or T_amb_K",
                      inputs[k]);
      return HT_ENOTFOUND;
    }
  }
  const int ns = ht_world_signal_count(w);
  int* out_idx = malloc(sizeof(int) * (size_t)noutputs);
  if (!out_idx) return HT_ENOMEM;
  for (int k = 0; k < noutputs; ++k) {
    out_idx[k] = ht_world_signal_index(w, outputs[k]);
    if (out_idx[k] < 0) {
      ht_format_error(err, errlen, "output '%s': no such signal", outputs[k]);
      free(out_idx);
      return HT_ENOTFOUND;
    }
  }
  const int m = ninputs, p = noutputs;
  /* full-size work arrays */
  double* y = calloc((size_t)n, sizeof *y);
  double* yp = calloc((size_t)n, sizeof *yp);
  double* f0 = calloc((size_t)n, sizeof *f0);
  double* fp = calloc((size_t)n, sizeof *fp);
  double* fm = calloc((size_t)n, sizeof *fm);
  double* s0 = calloc((size_t)ns, sizeof *s0);
  double* sp = calloc((size_t)ns, sizeof *sp);
  double* sm = calloc((size_t)ns, sizeof *sm);
  double* h = calloc((size_t)n, sizeof *h);
  double* Af = calloc((size_t)n * (size_t)n, sizeof *Af);
  double* Bf = calloc((size_t)n * (size_t)(m ? m : 1), sizeof *Bf);
  double* Cf = calloc((size_t)p * (size_t)n, sizeof *Cf);
  double* Df = calloc((size_t)p * (size_t)(m ? m : 1), sizeof *Df);
  int* keep = calloc((size_t)n, sizeof *keep);
  int rc = HT_OK;
  double in[HT_LIN_NINPUTS], inp[HT_LIN_NINPUTS];
  if (!y || !yp || !f0 || !fp || !fm || !s0 || !sp || !sm || !h || !Af || !Bf || !Cf || !Df || !keep) {
    rc = HT_ENOMEM;
    goto done;
  }
  rc = ht_world_get_y_(w, y, in);
  if (rc == HT_OK) rc = ht_world_eval_(w, y, in, f0, s0);
  if (rc != HT_OK) goto done;
  for (int j = 0; j < n && rc == HT_OK; ++j) {
    double fl;
    state_kind(ht_world_state_name_(w, j), &fl);
    h[j] = 1e-5 * fmax(fabs(y[j]), fl);
    memcpy(yp, y, sizeof(double) * (size_t)n);
    yp[j] = y[j] + h[j];
    rc = ht_world_eval_(w, yp, in, fp, sp);
    yp[j] = y[j] - h[j];
    if (rc == HT_OK) rc = ht_world_eval_(w, yp, in, fm, sm);
    for (int i = 0; i < n; ++i) Af[i * n + j] = (fp[i] - fm[i]) / (2.0 * h[j]);
    for (int k = 0; k < p; ++k) Cf[k * n + j] = (sp[out_idx[k]] - sm[out_idx[k]]) / (2.0 * h[j]);
  }
  for (int k = 0; k < m && rc == HT_OK; ++k) {
    const int ii = in_idx[k];
    const double hu = 1e-5 * fmax(fabs(in[ii]), k_in_floor[ii]);
    memcpy(inp, in, sizeof in);
    inp[ii] = in[ii] + hu;
    rc = ht_world_eval_(w, y, inp, fp, sp);
    inp[ii] = in[ii] - hu;
    if (rc == HT_OK) rc = ht_world_eval_(w, y, inp, fm, sm);
    for (int i = 0; i < n; ++i) Bf[i * m + k] = (fp[i] - fm[i]) / (2.0 * hu);
    for (int r = 0; r < p; ++r) Df[r * m + k] = (sp[out_idx[r]] - sm[out_idx[r]]) / (2.0 * hu);
  }
  if (rc != HT_OK) goto done;
  /* drop the states that enter nothing (rotor angles, energy integrals) */
  int nx = 0;
  for (int j = 0; j < n; ++j) {
    int zero = 1;
    for (int i = 0; i < n && zero; ++i)
      if (Af[i * n + j] != 0.0) zero = 0;
    for (int k = 0; k < p && zero; ++k)
      if (Cf[k * n + j] != 0.0) zero = 0;
    keep[j] = !zero;
    nx += keep[j];
  }
  L->nx = nx;
  L->nu = m;
  L->ny = p;
  L->dropped = n - nx;
  L->t_s = ht_world_time(w);
  L->A = calloc((size_t)nx * (size_t)nx + 1, sizeof(double));
  L->B = calloc((size_t)nx * (size_t)m + 1, sizeof(double));
  L->C = calloc((size_t)p * (size_t)nx + 1, sizeof(double));
  L->D = calloc((size_t)p * (size_t)m + 1, sizeof(double));
  L->states = calloc((size_t)nx + 1, sizeof(char*));
  L->state_units = calloc((size_t)nx + 1, sizeof(char*));
  L->inputs = calloc((size_t)m + 1, sizeof(char*));
  L->input_units = calloc((size_t)m + 1, sizeof(char*));
  L->outputs = calloc((size_t)p + 1, sizeof(char*));
  L->output_units = calloc((size_t)p + 1, sizeof(char*));
  L->x0 = calloc((size_t)nx + 1, sizeof(double));
  L->xdot0 = calloc((size_t)nx + 1, sizeof(double));
  L->hstep = calloc((size_t)nx + 1, sizeof(double));
  L->u0 = calloc((size_t)m + 1, sizeof(double));
  L->y0 = calloc((size_t)p + 1, sizeof(double));
  L->eig_re = calloc((size_t)nx + 1, sizeof(double));
  L->eig_im = calloc((size_t)nx + 1, sizeof(double));
  L->eig_state = calloc((size_t)nx + 1, sizeof(int));
  if (!L->A || !L->B || !L->C || !L->D || !L->states || !L->state_units || !L->inputs ||
      !L->input_units || !L->outputs || !L->output_units || !L->x0 || !L->xdot0 || !L->hstep ||
      !L->u0 || !L->y0 || !L->eig_re || !L->eig_im || !L->eig_state) {
    rc = HT_ENOMEM;
    goto done;
  }
  for (int j = 0, a = 0; j < n; ++j) {
    if (!keep[j]) continue;
    double fl;
    const char* nm = ht_world_state_name_(w, j);
    L->states[a] = dupstr(nm);
    L->state_units[a] = state_kind(nm, &fl);
    L->x0[a] = y[j];
    L->xdot0[a] = f0[j];
    L->hstep[a] = h[j];
    for (int i = 0, b = 0; i < n; ++i)
      if (keep[i]) L->A[b++ * nx + a] = Af[i * n + j];
    for (int k = 0; k < p; ++k) L->C[k * nx + a] = Cf[k * n + j];
    a++;
  }
  for (int i = 0, b = 0; i < n; ++i)
    if (keep[i]) {
      for (int k = 0; k < m; ++k) L->B[b * m + k] = Bf[i * m + k];
      b++;
    }
  for (int k = 0; k < m; ++k) {
    L->inputs[k] = dupstr(inputs[k]);
    L->input_units[k] = k_in_units[in_idx[k]];
    L->u0[k] = in[in_idx[k]];
  }
  for (int r = 0; r < p; ++r) {
    L->outputs[r] = dupstr(outputs[r]);
    const char* u = ht_world_signal_unit(w, out_idx[r]);
    L->output_units[r] = dupstr(u ? u : "-");
    L->y0[r] = s0[out_idx[r]];
    for (int k = 0; k < m; ++k) L->D[r * m + k] = Df[r * m + k];
  }
  rc = eigen(L);
done:
  free(y); free(yp); free(f0); free(fp); free(fm); free(s0); free(sp); free(sm); free(h);
  free(Af); free(Bf); free(Cf); free(Df); free(keep); free(out_idx);
  if (rc != HT_OK) {
    ht_linear_free(L);
    if (rc == HT_ENOMEM) ht_format_error(err, errlen, "out of memory");
    else if (err && !err[0]) ht_format_error(err, errlen, "%s: %s", ht_code_name(rc), ht_world_errmsg(w));
  }
  return rc;
}

typedef struct rest_stop {
  int (*stop)(void*);
  void* user;
  int asked;
} rest_stop;

static int rest_sample(ht_world* w, void* user) {
  (void)w;
  rest_stop* r = user;
  if (r->stop(r->user)) r->asked = 1;
  return r->asked;
}

int ht_world_run_to_rest(ht_world* w, double t_max_s, double* t_rest_s) {
  return ht_world_run_to_rest_stop(w, t_max_s, NULL, NULL, t_rest_s);
}

/* Whether w is at rest (every state's rate times 100 s at most 1e-6 of its
 * scale; angles and energy integrals left out) into *rest, and the state
 * furthest from it (the largest such ratio) into *worst and *ratio; HT_OK or
 * a negative code. */
static int rest_ratio(ht_world* w, double* y, double* f, int n, int* rest, int* worst,
                      double* ratio) {
  double in[HT_LIN_NINPUTS];
  int r = ht_world_get_y_(w, y, in);
  if (r == HT_OK) r = ht_world_eval_(w, y, in, f, NULL);
  if (r != HT_OK) return r;
  *rest = 1;
  *worst = -1;
  *ratio = 0.0;
  for (int i = 0; i < n; ++i) {
    double fl;
    const char* u = state_kind(ht_world_state_name_(w, i), &fl);
    /* angles turn with the speed, energy integrals grow */
    if (!strcmp(u, "rad") || strstr(ht_world_state_name_(w, i), "integral")) continue;
    if (fabs(f[i]) * 100.0 > 1e-6 * fmax(fabs(y[i]), fl)) *rest = 0;
    const double q = fabs(f[i]) * 100.0 / (1e-6 * fmax(fabs(y[i]), fl));
    if (q > *ratio || *worst < 0) *worst = i, *ratio = q;
  }
  return HT_OK;
}

int ht_world_run_to_rest_stop(ht_world* w, double t_max_s, int (*stop)(void* user), void* user,
                              double* t_rest_s) {
  rest_stop rs = {stop, user, 0};
  const int n = ht_world_state_size_(w);
  if (n <= 0) return HT_ESTATE;
  double* y = calloc((size_t)n, sizeof *y);
  double* f = calloc((size_t)n, sizeof *f);
  if (!y || !f) {
    free(y); free(f);
    return HT_ENOMEM;
  }
  int rc = HT_ESOLVER;
  for (;;) {
    int rest, worst;
    double ratio;
    int r = rest_ratio(w, y, f, n, &rest, &worst, &ratio);
    if (r != HT_OK) {
      rc = r;
      break;
    }
    if (rest) {
      rc = HT_OK;
      break;
    }
    const double t = ht_world_time(w);
    if (t >= t_max_s) break;
    r = ht_world_run(w, fmin(t + 50.0, t_max_s), stop ? rest_sample : NULL, &rs);
    if (r != HT_OK) {
      rc = r;
      break;
    }
    if (rs.asked) {
      rc = HT_ESTATE;
      break;
    }
  }
  if (t_rest_s) *t_rest_s = ht_world_time(w);
  free(y);
  free(f);
  return rc;
}

int ht_world_unrest(ht_world* w, char* msg, size_t n) {
  if (msg && n) msg[0] = '\0';
  const int ns = ht_world_state_size_(w);
  if (ns <= 0) return HT_ESTATE;
  double* y = calloc((size_t)ns, sizeof *y);
  double* f = calloc((size_t)ns, sizeof *f);
  int rest = 1, worst = -1;
  double ratio = 0;
  int rc = (!y || !f) ? HT_ENOMEM : rest_ratio(w, y, f, ns, &rest, &worst, &ratio);
  if (rc == HT_OK && !rest && worst >= 0) {
    double fl;
    const char* name = ht_world_state_name_(w, worst);
    const char* u = state_kind(name, &fl);
    ht_format_error(msg, n, "%s = %.6g %s still changing by %.3g %s/s at t = %g s", name, y[worst],
                    u, f[worst], u, ht_world_time(w));
  }
  free(y);
  free(f);
  return rc == HT_OK ? !rest : rc;
}

int ht_linear_freqresp(const ht_linear* l, int iu, int iy, double omega, double* re, double* im) {
  if (!l || iu < 0 || iu >= l->nu || iy < 0 || iy >= l->ny) return HT_EINVAL;
  const int n = l->nx;
  double _Complex g = l->D[iy * l->nu + iu];
  if (n > 0) {
    double _Complex* M = malloc(sizeof(double _Complex) * (size_t)n * (size_t)n);
    double _Complex* b = malloc(sizeof(double _Complex) * (size_t)n);
    int* ipiv = malloc(sizeof(int) * (size_t)n);
    int info = 0;
    if (!M || !b || !ipiv) {
      free(M); free(b); free(ipiv);
      return HT_ENOMEM;
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) M[j * n + i] = -l->A[i * n + j]; /* column-major */
      M[i * n + i] += I * omega;
      b[i] = l->B[i * l->nu + iu];
    }
    info = LAPACKE_zgesv_work(LAPACK_COL_MAJOR, n, 1, M, n, ipiv, b, n);
    if (info == 0)
      for (int i = 0; i < n; ++i) g += l->C[iy * n + i] * b[i];
    free(M); free(b); free(ipiv);
    if (info != 0) return HT_ESOLVER;
  }
  *re = creal(g);
  *im = cimag(g);
  return HT_OK;
}

#ifdef HT_HAVE_MATIO
/* A double matrix from a row-major array (MAT is column-major). */
static matvar_t* mat_matrix(const char* name, const double* a, int rows, int cols) {
  double* t = malloc(sizeof(double) * (size_t)(rows * cols > 0 ? rows * cols : 1));
  if (!t) return NULL;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) t[j * rows + i] = a[i * cols + j];
  size_t dims[2] = {(size_t)rows, (size_t)cols};
  matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, t, 0);
  free(t);
  return v;
}

/* An n x 1 cell of strings (UTF-16 code units, as results.c writes). */
static matvar_t* mat_names(const char* name, char* const* v, int n) {
  size_t dims[2] = {(size_t)n, 1};
  matvar_t** cells = calloc((size_t)n + 1, sizeof *cells);
  if (!cells) return NULL;
  for (int i = 0; i < n; ++i) {
    const size_t len = strlen(v[i]);
    unsigned short* w = malloc(sizeof(unsigned short) * (len ? len : 1));
    if (!w) break;
    for (size_t k = 0; k < len; ++k) w[k] = (unsigned char)v[i][k];
    size_t d[2] = {1, len};
    cells[i] = Mat_VarCreate(NULL, MAT_C_CHAR, MAT_T_UINT16, 2, d, w, 0);
    free(w);
  }
  matvar_t* c = Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, 2, dims, cells, 0);
  free(cells); /* the cell variable keeps the element pointers */
  return c;
}
#endif

int ht_linear_write_mat(const ht_linear* L, const char* path, char* err, size_t errlen) {
#ifdef HT_HAVE_MATIO
  /* the files module's rules: no directory, dangling link or input of the
   * run; a temporary file beside the target, renamed into place */
  char target[4096], tmp[4096 + 64];
  int stream = 0;
  int rc = ht_output_resolve(path, 0, target, sizeof target, &stream, err, errlen);
  if (rc != HT_OK) return rc;
  const int fd = ht_output_temp(target, tmp, sizeof tmp);
  if (fd < 0) {
    ht_format_error(err, errlen, "cannot create a temporary file beside '%s'", path);
    return HT_EFILE;
  }
  close(fd);
  mat_t* mat = Mat_CreateVer(tmp, NULL, MAT_FT_MAT5);
  if (!mat) {
    remove(tmp);
    ht_format_error(err, errlen, "cannot create MAT file '%s'", tmp);
    return HT_EFILE;
  }
  const int nx = L->nx;
  double* eig = calloc((size_t)(nx > 0 ? nx : 1) * 4, sizeof(double));
  double op[1] = {L->t_s};
  int bad = !eig;
  for (int k = 0; k < nx && eig; ++k) {
    eig[k * 4 + 0] = L->eig_re[k];
    eig[k * 4 + 1] = L->eig_im[k];
    eig[k * 4 + 2] = L->eig_re[k] != 0.0 ? -1.0 / L->eig_re[k] : INFINITY;
    eig[k * 4 + 3] = L->eig_state[k] + 1; /* 1-based, as MATLAB indexes */
  }
  matvar_t* vars[] = {
      mat_matrix("A", L->A, nx, nx), mat_matrix("B", L->B, nx, L->nu), mat_matrix("C", L->C, L->ny, nx),
      mat_matrix("D", L->D, L->ny, L->nu), mat_matrix("x0", L->x0, nx, 1), mat_matrix("u0", L->u0, L->nu, 1),
      mat_matrix("y0", L->y0, L->ny, 1), eig ? mat_matrix("eigenvalues", eig, nx, 4) : NULL,
      mat_matrix("t_s", op, 1, 1), mat_names("states", L->states, nx), mat_names("inputs", L->inputs, L->nu),
      mat_names("outputs", L->outputs, L->ny)};
  for (size_t i = 0; i < sizeof vars / sizeof vars[0]; ++i) {
    if (!vars[i] || Mat_VarWrite(mat, vars[i], MAT_COMPRESSION_NONE) != 0) bad = 1;
    if (vars[i]) Mat_VarFree(vars[i]);
  }
  free(eig);
  if (Mat_Close(mat) != 0) bad = 1;
  if (bad || rename(tmp, target) != 0) {
    remove(tmp);
    ht_format_error(err, errlen, "writing MAT file '%s' failed", path);
    return HT_EFILE;
  }
  return HT_OK;
#else
  (void)L;
  (void)path;
  ht_format_error(err, errlen, "this build has no MAT-file support (libmatio): write a .json");
  return HT_EINVAL;
#endif
}
