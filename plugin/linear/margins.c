/* margins.c -- gain, phase and delay margins of a sampled loop
 * (ht_sampled_loop_margins, hydrotherm_linear.h) and of a scenario's control
 * loops (ht_scenario_margins, hydrotherm_control.h).
 *
 * The loop: a ZOH-sampled plant and a discrete controller at period h whose
 * command moves every hold-th sample.  Broken at plant input k (a signal w
 * held over each lifted period T = hold h in place of the controller's
 * command k; the controller itself runs on, believing its command went
 * out), one period maps the lifted state s = [x; u_applied; q; u_held] to
 * s+ = Phi s + Gamma w, and the controller's candidate command k at the
 * period's first sample is v = H s.  The return is g(z) = H (zI - Phi)^-1
 * Gamma at z = e^{j w T}; closing the loop is w = v, so the loop gain in the
 * negative-feedback convention is L = -g.  A delay tau on the broken input
 * closes w = e^{-j w tau} v: the loop goes unstable first where |g| = 1 and
 * tau = arg(g)/w (arg in [0, 2 pi)), so the delay margin is that, the
 * smallest over the crossovers, and the phase margin is arg(g) in (-180,
 * 180] deg.  All inputs broken at once: g is a matrix and the same holds for
 * each of its eigenvalues (characteristic loci), for a delay common to all
 * inputs.  Crossovers are bracketed on a logarithmic grid of frequencies
 * over (0, pi/T) and refined by bisection.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_linear.h"
#include "hydrotherm/hydrotherm_control.h"

#include <complex.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ht_base.h"
#include "lq.h"
#include "lqi.h"
#include "mpc.h"
#include "rig.h" /* ht_bench_controller_params */

#define PI 3.14159265358979323846
#define NGRID 1200
#define NBISECT 60

/* The lifted loop broken at the inputs of mask. */
typedef struct lifted {
  int ns, nb, bk[8];
  double T;
  double *Phi, *Gam, *H; /* ns*ns, ns*nb, nb*ns */
} lifted;

static void lifted_free(lifted* f) {
  free(f->Phi);
  free(f->Gam);
  free(f->H);
  memset(f, 0, sizeof *f);
}

static int check(const ht_sampled_loop* L, char* err, size_t errlen) {
  if (!L || L->nx < 1 || L->nu < 1 || L->nu > 8 || L->ny < 1 || L->nq < 0 || !L->Ad || !L->Bd || !L->Cd ||
      (L->nq > 0 && (!L->Ac || !L->Bc || !L->Cc || !L->Ec)) || !L->Dc || !(L->h_s > 0) || L->hold < 1) {
    ht_format_error(err, errlen, "sampled loop: expected nx, nu (1..8), ny >= 1, nq >= 0, its matrices, h_s > 0 and hold >= 1");
    return HT_EINVAL;
  }
  return HT_OK;
}

static int lift(const ht_sampled_loop* L, unsigned mask, lifted* f) {
  memset(f, 0, sizeof *f);
  const int nx = L->nx, nu = L->nu, ny = L->ny, nq = L->nq;
  const int X0 = 0, A0 = nx, Q0 = nx + nu, H0 = nx + nu + nq, ns = nx + 2 * nu + nq;
  int nb = 0;
  for (int i = 0; i < nu; ++i)
    if (mask >> i & 1) f->bk[nb++] = i;
  f->ns = ns, f->nb = nb, f->T = L->h_s * L->hold;
  double *Y = ht_lq_zeros(ny * ns), *Cm = ht_lq_zeros(nu * ns), *U = ht_lq_zeros(nu * ns), *S = ht_lq_zeros(ns * ns);
  double *G = ht_lq_zeros(ns * (nb ? nb : 1)), *T1 = ht_lq_zeros(ns * ns), *T2 = ht_lq_zeros(ns * (nb ? nb : 1));
  f->Phi = ht_lq_zeros(ns * ns), f->Gam = ht_lq_zeros(ns * (nb ? nb : 1)), f->H = ht_lq_zeros((nb ? nb : 1) * ns);
  int rc = (Y && Cm && U && S && G && T1 && T2 && f->Phi && f->Gam && f->H) ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) {
    for (int r = 0; r < ny; ++r) {
      for (int j = 0; j < nx; ++j) Y[r * ns + X0 + j] = L->Cd[r * nx + j];
      if (L->Dd)
        for (int j = 0; j < nu; ++j) Y[r * ns + A0 + j] = L->Dd[r * nu + j];
    }
    /* the candidate command c = Cc q + Dc y */
    for (int i = 0; i < nu; ++i)
      for (int j = 0; j < ns; ++j) {
        double v = (j >= Q0 && j < H0) ? L->Cc[i * nq + (j - Q0)] : 0.0;
        for (int r = 0; r < ny; ++r) v += L->Dc[i * ny + r] * Y[r * ns + j];
        Cm[i * ns + j] = v;
      }
    for (int b = 0; b < nb; ++b)
      for (int j = 0; j < ns; ++j) f->H[b * ns + j] = Cm[f->bk[b] * ns + j];
    for (int i = 0; i < ns; ++i) f->Phi[i * ns + i] = 1.0;
    for (int step = 0; step < L->hold; ++step) {
      /* u: the candidate at the period's first sample, else the held one */
      memset(U, 0, sizeof(double) * (size_t)(nu * ns));
      for (int i = 0; i < nu; ++i)
        if (step == 0)
          memcpy(U + i * ns, Cm + i * ns, sizeof(double) * (size_t)ns);
        else
          U[i * ns + H0 + i] = 1.0;
      memset(S, 0, sizeof(double) * (size_t)(ns * ns));
      memset(G, 0, sizeof(double) * (size_t)(ns * (nb ? nb : 1)));
      /* applied: w on the broken inputs, u on the others */
      for (int i = 0; i < nu; ++i) {
        const int br = mask >> i & 1;
        for (int j = 0; j < ns; ++j) {
          const double ap = br ? 0.0 : U[i * ns + j];
          S[(A0 + i) * ns + j] = ap;
          for (int r = 0; r < nx; ++r) S[(X0 + r) * ns + j] += L->Bd[r * nu + i] * ap;
        }
        if (br) {
          int b = 0;
          while (f->bk[b] != i) ++b;
          G[(A0 + i) * nb + b] = 1.0;
          for (int r = 0; r < nx; ++r) G[(X0 + r) * nb + b] = L->Bd[r * nu + i];
        }
      }
      for (int r = 0; r < nx; ++r)
        for (int j = 0; j < nx; ++j) S[(X0 + r) * ns + X0 + j] += L->Ad[r * nx + j];
      for (int r = 0; r < nq; ++r)
        for (int j = 0; j < ns; ++j) {
          double v = (j >= Q0 && j < H0) ? L->Ac[r * nq + (j - Q0)] : 0.0;
          for (int l = 0; l < ny; ++l) v += L->Bc[r * ny + l] * Y[l * ns + j];
          for (int l = 0; l < nu; ++l) v += L->Ec[r * nu + l] * U[l * ns + j];
          S[(Q0 + r) * ns + j] = v;
        }
      for (int i = 0; i < nu; ++i) memcpy(S + (H0 + i) * ns, U + i * ns, sizeof(double) * (size_t)ns);
      /* Phi = S Phi, Gam = S Gam + G */
      ht_lq_mm(ns, ns, ns, S, f->Phi, T1);
      memcpy(f->Phi, T1, sizeof(double) * (size_t)(ns * ns));
      if (nb) {
        ht_lq_mm(ns, ns, nb, S, f->Gam, T2);
        for (int i = 0; i < ns * nb; ++i) f->Gam[i] = T2[i] + G[i];
      }
    }
  }
  free(Y); free(Cm); free(U); free(S); free(G); free(T1); free(T2);
  if (rc != HT_OK) lifted_free(f);
  return rc;
}

/* g(e^{j w T}) (nb x nb, row-major) */
static int response(const lifted* f, double w, double _Complex* g) {
  const int n = f->ns, nb = f->nb;
  double _Complex* M = malloc(sizeof(double _Complex) * (size_t)(n * n));
  double _Complex* b = malloc(sizeof(double _Complex) * (size_t)(n * nb));
  int* ip = malloc(sizeof(int) * (size_t)n);
  int info = -1;
  if (M && b && ip) {
    const double _Complex z = cexp(I * w * f->T);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) M[j * n + i] = -f->Phi[i * n + j];
      M[i * n + i] += z;
      for (int c = 0; c < nb; ++c) b[c * n + i] = f->Gam[i * nb + c];
    }
    info = LAPACKE_zgesv_work(LAPACK_COL_MAJOR, n, nb, M, n, ip, b, n);
    if (info == 0)
      for (int r = 0; r < nb; ++r)
        for (int c = 0; c < nb; ++c) {
          double _Complex v = 0;
          for (int i = 0; i < n; ++i) v += f->H[r * n + i] * b[c * n + i];
          g[r * nb + c] = v;
        }
  }
  free(M); free(b); free(ip);
  return info == 0 ? HT_OK : HT_ESOLVER;
}

/* The characteristic gains at w, by modulus ascending (nb <= 2). */
static int gains(const lifted* f, double w, double _Complex* lam) {
  double _Complex g[4];
  int rc = response(f, w, g);
  if (rc != HT_OK) return rc;
  if (f->nb == 1) {
    lam[0] = g[0];
    return HT_OK;
  }
  const double _Complex tr = g[0] + g[3], det = g[0] * g[3] - g[1] * g[2];
  const double _Complex d = csqrt(tr * tr / 4.0 - det);
  lam[0] = tr / 2.0 + d, lam[1] = tr / 2.0 - d;
  if (cabs(lam[1]) < cabs(lam[0])) {
    const double _Complex t = lam[0];
    lam[0] = lam[1], lam[1] = t;
  }
  return HT_OK;
}

/* spectral radius of the loop with every input closed (1 if stable: < 1) */
static int nominal_stable(const ht_sampled_loop* L, int* stable) {
  lifted f;
  int rc = lift(L, 0u, &f);
  if (rc != HT_OK) return rc;
  const int n = f.ns;
  double *a = malloc(sizeof(double) * (size_t)(n * n)), *wr = malloc(sizeof(double) * (size_t)n),
         *wi = malloc(sizeof(double) * (size_t)n);
  rc = (a && wr && wi) ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) a[j * n + i] = f.Phi[i * n + j];
    rc = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', n, a, n, wr, wi, NULL, 1, NULL, 1) == 0 ? HT_OK : HT_ESOLVER;
    if (rc == HT_OK) {
      double rho = 0;
      for (int i = 0; i < n; ++i) rho = fmax(rho, hypot(wr[i], wi[i]));
      *stable = rho < 1.0;
    }
  }
  free(a); free(wr); free(wi);
  lifted_free(&f);
  return rc;
}

static double arg_pos(double _Complex v) { /* arg in [0, 2 pi) */
  double a = carg(v);
  return a < 0 ? a + 2 * PI : a;
}

int ht_sampled_loop_response(const ht_sampled_loop* L, int k, double w, double* re, double* im) {
  if (check(L, NULL, 0) != HT_OK || k < 0 || k >= L->nu || !re || !im) return HT_EINVAL;
  lifted f;
  int rc = lift(L, 1u << k, &f);
  if (rc != HT_OK) return rc;
  double _Complex g;
  rc = response(&f, w, &g);
  lifted_free(&f);
  if (rc == HT_OK) *re = -creal(g), *im = -cimag(g);
  return rc;
}

int ht_sampled_loop_margins(const ht_sampled_loop* L, int k, ht_margins* out, char* err, size_t errlen) {
  int rc = check(L, err, errlen);
  if (rc != HT_OK) return rc;
  if (!out || k < -1 || k >= L->nu || (k < 0 && L->nu > 2)) {
    ht_format_error(err, errlen, "sampled loop: input %d: expected 0..%d, or -1 with at most 2 inputs", k, L->nu - 1);
    return HT_EINVAL;
  }
  *out = (ht_margins){.wc_rad_s = NAN, .pm_deg = NAN, .dm_s = INFINITY, .gm_dB = INFINITY, .w180_rad_s = NAN,
                      .gm_low_dB = -INFINITY};
  if ((rc = nominal_stable(L, &out->stable)) != HT_OK) return rc;
  lifted f;
  if ((rc = lift(L, k < 0 ? (1u << L->nu) - 1u : 1u << k, &f)) != HT_OK) return rc;
  const int nl = f.nb; /* characteristic gains per frequency */
  const double wmax = 0.999 * PI / f.T, wmin = 1e-7 * wmax;
  double _Complex prev[2], cur[2];
  double wp = wmin;
  rc = gains(&f, wp, prev);
  for (int i = 1; rc == HT_OK && i < NGRID; ++i) {
    const double w = wmin * pow(wmax / wmin, (double)i / (NGRID - 1));
    if ((rc = gains(&f, w, cur)) != HT_OK) break;
    for (int l = 0; l < nl; ++l) {
      /* a gain crossover |g| = 1 between wp and w */
      const double a0 = log(cabs(prev[l])), a1 = log(cabs(cur[l]));
      if (isfinite(a0) && isfinite(a1) && (a0 > 0) != (a1 > 0)) {
        double lo = wp, hi = w, flo = a0;
        double _Complex gm[2];
        for (int it = 0; it < NBISECT && rc == HT_OK; ++it) {
          const double mid = sqrt(lo * hi);
          if ((rc = gains(&f, mid, gm)) != HT_OK) break;
          const double fm = log(cabs(gm[l]));
          if ((fm > 0) == (flo > 0))
            lo = mid, flo = fm;
          else
            hi = mid;
        }
        const double wc = sqrt(lo * hi);
        if (rc == HT_OK && (rc = gains(&f, wc, gm)) == HT_OK) {
          ++out->crossovers;
          const double ap = arg_pos(gm[l]), dm = ap / wc;
          if (dm < out->dm_s) {
            out->dm_s = dm, out->wc_rad_s = wc;
            out->pm_deg = (ap > PI ? ap - 2 * PI : ap) * 180.0 / PI;
          }
        }
      }
      /* a phase crossover (g real positive: L on the negative real axis) */
      if (nl == 1 && rc == HT_OK && (cimag(prev[0]) > 0) != (cimag(cur[0]) > 0) && creal(prev[0]) > 0 &&
          creal(cur[0]) > 0) {
        double lo = wp, hi = w, flo = cimag(prev[0]);
        double _Complex gm[2];
        for (int it = 0; it < NBISECT && rc == HT_OK; ++it) {
          const double mid = sqrt(lo * hi);
          if ((rc = gains(&f, mid, gm)) != HT_OK) break;
          if ((cimag(gm[0]) > 0) == (flo > 0))
            lo = mid, flo = cimag(gm[0]);
          else
            hi = mid;
        }
        const double w180 = sqrt(lo * hi);
        if (rc == HT_OK && (rc = gains(&f, w180, gm)) == HT_OK) {
          const double db = -20.0 * log10(cabs(gm[0]));
          if (db > 0 && db < out->gm_dB) out->gm_dB = db, out->w180_rad_s = w180;
          if (db < 0 && db > out->gm_low_dB) out->gm_low_dB = db;
        }
      }
    }
    prev[0] = cur[0], prev[1] = cur[1];
    wp = w;
  }
  lifted_free(&f);
  if (rc != HT_OK) ht_format_error(err, errlen, "sampled loop: the frequency response failed (LAPACK)");
  return rc;
}

/* ---- the scenario's loops ---- */

/* The LQ laws' controller (LQI; MPC with its grid gain and hold) on the
 * law's estimator: q = [x^; xi (; xp); u_prev]. */
typedef struct lawss {
  int nq, ny, nu;
  double *Ac, *Bc, *Cc, *Dc, *Ec;
} lawss;

static void lawss_free(lawss* s) {
  free(s->Ac); free(s->Bc); free(s->Cc); free(s->Dc); free(s->Ec);
  memset(s, 0, sizeof *s);
}

static int lawss_alloc(lawss* s, int nq) {
  const int ny = HT_LQ_NY, nu = HT_LQ_NU;
  s->nq = nq, s->ny = ny, s->nu = nu;
  s->Ac = ht_lq_zeros(nq * nq), s->Bc = ht_lq_zeros(nq * ny), s->Cc = ht_lq_zeros(nu * nq);
  s->Dc = ht_lq_zeros(nu * ny), s->Ec = ht_lq_zeros(nq * nu);
  return (s->Ac && s->Bc && s->Cc && s->Dc && s->Ec) ? HT_OK : HT_ENOMEM;
}

/* x^ is corrected xc = (I - L Cm) x^ + L y - L Dm u_prev, the command is
 * -Kx xc - Ki xi - Kp xp, x^+ = Ad xc + Bd u, xi+ = xi + h y_0 (the sensed
 * T_e), xp+ = xp + h y_3 (the pump's speed; with ht_lq_ni 2),
 * u_prev+ = u.  Ki: the error integral's gains (2), Kp the pump integral's. */
static int lq_controller(const ht_lq_model* m, const double* Kx, const double* Ki, const double* Kp,
                         lawss* s) {
  const int n = m->nx, ny = HT_LQ_NY, nu = HT_LQ_NU, ni = ht_lq_ni(m), nq = n + ni + nu;
  int rc = lawss_alloc(s, nq);
  double *IL = ht_lq_zeros(n * n), *LD = ht_lq_zeros(n * nu), *T = ht_lq_zeros(n * n);
  if (rc == HT_OK && (!IL || !LD || !T)) rc = HT_ENOMEM;
  if (rc == HT_OK) {
    ht_lq_mm(n, ny, n, m->L, m->Cm, T);
    for (int i = 0; i < n * n; ++i) IL[i] = -T[i];
    for (int i = 0; i < n; ++i) IL[i * n + i] += 1.0;
    ht_lq_mm(n, ny, nu, m->L, m->Dm, LD);
    /* the command's rows */
    for (int k = 0; k < nu; ++k) {
      for (int j = 0; j < n; ++j) {
        double v = 0;
        for (int l = 0; l < n; ++l) v -= Kx[k * n + l] * IL[l * n + j];
        s->Cc[k * nq + j] = v;
      }
      s->Cc[k * nq + n] = -Ki[k];
      if (ni == 2) s->Cc[k * nq + n + 1] = -Kp[k];
      for (int j = 0; j < nu; ++j) {
        double v = 0;
        for (int l = 0; l < n; ++l) v += Kx[k * n + l] * LD[l * nu + j];
        s->Cc[k * nq + n + ni + j] = v;
      }
      for (int r = 0; r < ny; ++r) {
        double v = 0;
        for (int l = 0; l < n; ++l) v -= Kx[k * n + l] * m->L[l * ny + r];
        s->Dc[k * ny + r] = v;
      }
    }
    /* the estimate's rows: x^+ = Ad IL x^ + Ad L y - Ad L Dm u_prev + Bd u */
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        double v = 0;
        for (int l = 0; l < n; ++l) v += m->Ad[i * n + l] * IL[l * n + j];
        s->Ac[i * nq + j] = v;
      }
      for (int j = 0; j < nu; ++j) {
        double v = 0;
        for (int l = 0; l < n; ++l) v -= m->Ad[i * n + l] * LD[l * nu + j];
        s->Ac[i * nq + n + ni + j] = v;
      }
      for (int r = 0; r < ny; ++r) {
        double v = 0;
        for (int l = 0; l < n; ++l) v += m->Ad[i * n + l] * m->L[l * ny + r];
        s->Bc[i * ny + r] = v;
      }
      for (int j = 0; j < nu; ++j) s->Ec[i * nu + j] = m->Bd[i * nu + j];
    }
    s->Ac[n * nq + n] = 1.0;
    s->Bc[n * ny + 0] = m->h;
    if (ni == 2) {
      s->Ac[(n + 1) * nq + n + 1] = 1.0;
      s->Bc[(n + 1) * ny + 3] = m->h;
    }
    for (int j = 0; j < nu; ++j) s->Ec[(n + ni + j) * nu + j] = 1.0;
  }
  free(IL); free(LD); free(T);
  return rc;
}

/* The PID (pid.h) without its clamps: q = [I; f], e = error_scale y_0,
 * I+ = I + K_I h e, raw = I+ + K_P e + K_D a (e - f), f+ = f + beta (e - f),
 * commands K_f raw; a command at its clamp at the operating point: none. */
static int pid_controller(const ht_config* c, const ht_lq_model* m, lawss* s) {
  int rc = lawss_alloc(s, 2);
  if (rc != HT_OK) return rc;
  ht_controller_params p;
  ht_bench_controller_params(c, &p);
  const double h = p.period_s, a = p.deriv_pole_rad_s, beta = 1.0 - exp(-a * h), es = p.error_scale;
  const double kf[2] = {p.K_f_fan, p.K_f_pump};
  const int ny = HT_LQ_NY;
  s->Ac[0] = 1.0;
  s->Ac[3] = 1.0 - beta;
  s->Bc[0 * ny + 0] = p.K_I * h * es;
  s->Bc[1 * ny + 0] = beta * es;
  for (int k = 0; k < 2; ++k) {
    const int free_ = m->u0[k] > m->u_lo[k] + 1e-9 && m->u0[k] < m->u_hi[k] - 1e-9;
    const double g = free_ ? kf[k] : 0.0;
    s->Cc[k * 2 + 0] = g;
    s->Cc[k * 2 + 1] = -g * p.K_D * a;
    s->Dc[k * ny + 0] = g * (p.K_I * h + p.K_P + p.K_D * a) * es;
  }
  return HT_OK;
}

static int loop_margins(const ht_lq_model* plant, const lawss* k, int hold, ht_law_margins* out, char* err,
                        size_t errlen) {
  const ht_sampled_loop L = {.nx = plant->nx, .nu = HT_LQ_NU, .ny = HT_LQ_NY, .nq = k->nq,
                             .Ad = plant->Ad, .Bd = plant->Bd, .Cd = plant->Cm, .Dd = plant->Dm,
                             .Ac = k->Ac, .Bc = k->Bc, .Cc = k->Cc, .Dc = k->Dc, .Ec = k->Ec,
                             .h_s = plant->h, .hold = hold};
  out->T_s = plant->h * hold;
  int rc = HT_OK;
  for (int v = 0; v < 2 && rc == HT_OK; ++v) rc = ht_sampled_loop_margins(&L, v, &out->valve[v], err, errlen);
  if (rc == HT_OK) rc = ht_sampled_loop_margins(&L, -1, &out->both, err, errlen);
  return rc;
}

/* a clone of c without the command delay (and one design point: the base
 * point's design is the same) */
static ht_config* undelayed(const ht_config* c) {
  ht_config* d = ht_config_clone(c);
  char e[256];
  if (d && (ht_config_set(d, "command_delay_s", 0.0, e, sizeof e) != HT_OK ||
            ht_config_set(d, "lq_schedule", 0.0, e, sizeof e) != HT_OK))
    ht_config_free(&d);
  return d;
}

int ht_scenario_margins(const ht_config* c0, const ht_design_options* o0, ht_law_margins* out, char* err,
                        size_t errlen) {
  if (!c0 || !out) return HT_EINVAL;
  if (err && errlen) err[0] = '\0';
  memset(out, 0, sizeof *out);
  double v = 0;
  if (ht_config_get(c0, "valve", &v) == HT_OK && v > 0.5) {
    /* a poppet valve is open or shut: the law's command is a PWM duty, and
     * the loop is linear only in the pulse-averaged model, which holds far
     * below the PWM frequency; a delay margin read off it would be a margin
     * on the duty's average, not on the pulses a delay shifts */
    double f = 1.0;
    ht_config_get(c0, "pwm_freq_Hz", &f);
    ht_format_error(err, errlen,
                    "the scenario has poppet valves (valve = poppet): their loop is switched by %g Hz PWM, "
                    "linear only in its pulse-averaged model, whose margins would be those of the duty's "
                    "average, not of the pulses a delay shifts; margins are computed for servo valves "
                    "(valve = servo); on poppet valves run the scenario with command_delay_s instead", f);
    return HT_EINVAL;
  }
  int rc = ht_lq_check_config(c0, "margins", err, errlen);
  if (rc != HT_OK) return rc;
  ht_config_get(c0, "controller", &v);
  out->law = v > 1.5 ? 2 : v > 0.5 ? 1 : 0;
  ht_config* c = undelayed(c0);
  ht_config* dc = o0 && o0->design ? undelayed(o0->design) : NULL;
  ht_design_options o = o0 ? *o0 : (ht_design_options){0};
  o.design = dc;
  ht_lq_model plant = {0};
  ht_controller law = {0};
  lawss k = {0};
  int have_plant = 0, hold = 1;
  rc = c && (!o0 || !o0->design || dc) ? HT_OK : HT_ENOMEM;
  /* the plant: the run's configuration at its operating point (the law's
   * own model when the law is designed on it) */
  if (rc == HT_OK && (out->law == 0 || dc)) {
    rc = ht_lq_model_build(c, "margins", &o, &plant, err, errlen);
    have_plant = rc == HT_OK;
  }
  const ht_lq_model* pm = &plant;
  if (rc == HT_OK && out->law == 0) rc = pid_controller(c, &plant, &k);
  if (rc == HT_OK && out->law > 0) rc = ht_scenario_controller_design(c, &o, &law, err, errlen);
  if (rc == HT_OK && out->law == 1) {
    const double *Kx, *Ki;
    const ht_lq_model* lm = ht_lqi_model(&law, &Kx, &Ki);
    rc = lm ? lq_controller(lm, Kx, Ki, Ki + HT_LQ_NU, &k) : HT_EINVAL;
    if (!dc) pm = lm;
  } else if (rc == HT_OK && out->law == 2) {
    const ht_lq_model* lm = ht_mpc_model(&law);
    ht_mpc_dims d;
    rc = lm && ht_mpc_get_dims(&law, &d) == HT_OK ? HT_OK : HT_EINVAL;
    double* K = rc == HT_OK ? ht_lq_zeros(2 * d.nz) : NULL;
    double* Kx = rc == HT_OK ? ht_lq_zeros(2 * lm->nx) : NULL;
    if (rc == HT_OK && (!K || !Kx)) rc = HT_ENOMEM;
    if (rc == HT_OK) rc = ht_mpc_lq_gain(&law, K);
    if (rc == HT_OK) {
      const int n = lm->nx;
      double Ki[2] = {K[n], K[d.nz + n]};
      const double Kp[2] = {d.nz == n + 2 ? K[n + 1] : 0.0, d.nz == n + 2 ? K[d.nz + n + 1] : 0.0};
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < n; ++j) Kx[i * n + j] = K[i * d.nz + j];
      hold = (int)floor(d.step_s / lm->h + 0.5);
      if (hold < 1) hold = 1;
      rc = lq_controller(lm, Kx, Ki, Kp, &k);
    }
    free(K);
    free(Kx);
    if (!dc) pm = lm;
  }
  if (rc == HT_OK) {
    out->u0_V[0] = pm->u0[0], out->u0_V[1] = pm->u0[1];
    rc = loop_margins(pm, &k, hold, out, err, errlen);
  }
  lawss_free(&k);
  ht_controller_free(&law);
  if (have_plant) ht_lq_model_free(&plant);
  ht_config_free(&c);
  ht_config_free(&dc);
  return rc;
}
