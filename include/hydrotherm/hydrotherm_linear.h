/* hydrotherm_linear.h -- the linear model of a world's plant at an operating
 * point: state-space matrices by central finite differences of the
 * same right-hand side the integrator calls, its eigenvalues, and its frequency
 * response.
 *
 * The plant is the continuous part of the world: the controller is not in it
 * (its commands are the inputs u_fan_V, u_pump_V, and the scenario's inputs
 * Q_in_W, v_ram_ms, T_amb_K may be inputs too).
 *
 *   dx/dt = A x + B u,   y = C x + D u       (deviations from the operating point)
 *
 * Matrices are row-major: A[i*nx + j] = d xdot_i / d x_j.
 *
 * A state whose column of A and C is zero enters nothing and is dropped: the
 * rotor angles of rigid rotors on their pins (integrals of their speeds) and
 * the energy integrals of the metrics.  An angle that enters something (a
 * compliant hub's twist) is kept.
 */
#ifndef HYDROTHERM_LINEAR_H
#define HYDROTHERM_LINEAR_H

#include "hydrotherm/hydrotherm_world.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ht_linear {
  int nx, nu, ny;
  double* A;              /* nx x nx                                          */
  double* B;              /* nx x nu                                          */
  double* C;              /* ny x nx                                          */
  double* D;              /* ny x nu                                          */
  char** states;          /* names of the kept states (nx)                    */
  const char** state_units; /* their units (nx; static strings)               */
  char** inputs;          /* input names (nu)                                 */
  const char** input_units;
  char** outputs;         /* output signal names (ny)                         */
  char** output_units;
  double* x0;             /* operating point: states, inputs, outputs         */
  double* u0;
  double* y0;
  double* xdot0;          /* the state rates there (0 at an equilibrium)      */
  double* hstep;          /* the finite-difference step of each state         */
  double* eig_re;         /* eigenvalues of A (nx)                            */
  double* eig_im;
  int* eig_state;         /* the state each belongs to most                   */
  double t_s;             /* time of the operating point                      */
  int dropped;            /* states dropped (entering nothing)                */
} ht_linear;

/* The linear model of an initialized (CVODE) world at its current state and
 * held inputs.  inputs: names among u_fan_V, u_pump_V, Q_in_W, v_ram_ms,
 * T_amb_K (NULL, 0: the first four); outputs: signal names (NULL, 0:
 * T_engine_K, T_radiator_K, fan_rpm, pump_rpm).  Returns HT_OK, HT_ENOTFOUND
 * (a name; err says which), HT_ESTATE, or HT_ENOMEM.  ht_linear_free releases. */
int ht_linearize(ht_world* w, const char* const* inputs, int ninputs, const char* const* outputs,
                 int noutputs, ht_linear* out, char* err, size_t errlen);
void ht_linear_free(ht_linear* l);

/* Runs w (its controller as built) until the plant is at rest: every state's
 * rate times 100 s is below 1e-6 of its scale (rates in ht_linear.hstep's
 * scale), checked every 50 s of simulated time, up to t_max_s.  HT_OK at rest
 * (*t_rest_s the time), HT_ESOLVER if it does not come to rest. */
int ht_world_run_to_rest(ht_world* w, double t_max_s, double* t_rest_s);
/* The same with a stop hook, asked at every controller sample: when it
 * returns nonzero the run stops there and this returns HT_ESTATE (*t_rest_s
 * the time reached).  stop NULL: ht_world_run_to_rest. */
int ht_world_run_to_rest_stop(ht_world* w, double t_max_s, int (*stop)(void* user), void* user,
                              double* t_rest_s);
/* Why w is not at rest: the state furthest from it (by the test above), its
 * value and rate, into msg ("" at rest).  1 not at rest, 0 at rest, or a
 * negative code. */
int ht_world_unrest(ht_world* w, char* msg, size_t n);

/* Frequency response G(j omega) from input iu to output iy: C (j omega I -
 * A)^-1 B + D (LAPACK zgesv).  HT_OK or HT_EINVAL. */
int ht_linear_freqresp(const ht_linear* l, int iu, int iy, double omega_rad_s, double* re,
                       double* im);

/* Writes the model as a MAT v5 file (libmatio): A, B, C, D, x0, u0, y0, t_s
 * (doubles), eigenvalues (nx x 4: re, im, time constant, 1-based index of its
 * state), states, inputs, outputs (cells of names).  Through a temporary file
 * renamed into place, under the files module's rules (hydrotherm_files.h:
 * no directory, dangling link or input of this process).  HT_OK, HT_EFILE,
 * or HT_EINVAL (such a path, or a build without matio). */
int ht_linear_write_mat(const ht_linear* l, const char* path, char* err, size_t errlen);

/* Index of a name in the model's inputs / outputs / states, or -1. */
int ht_linear_input_index(const ht_linear* l, const char* name);
int ht_linear_output_index(const ht_linear* l, const char* name);
int ht_linear_state_index(const ht_linear* l, const char* name);

#ifdef __cplusplus
}
#endif
#endif
