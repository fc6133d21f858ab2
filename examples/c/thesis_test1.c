/* thesis_test1.c -- thesis Test 1 (Frick 2007, Table 4.3, Figure 4.10) built
 * from components through the public C API, checked against ht_bench_build.
 *
 * The plant (SI units; values: the built-in thesis-bench set, read from a
 * default ht_config so they are the ones `hydrotherm params` lists):
 *   fan and pump rotors (Simbody bodies on pin joints), eq. (2.8):
 *     J dw/dt = D_m p_L - B w - T_load
 *   each driven by a servo-valve circuit: spool x = x_max u / u_max (first-order
 *   lag tau_valve), orifice flow eq. (2.34) with the M-file's effective
 *   coefficient (orifice_scale), motor line eq. (2.33):
 *     (V_t / beta) dp_L/dt = Q_valve(x, p_s - p_L) - D_m w - p_L / R_i
 *   engine and radiator nodes, eqs. (2.35), (2.36):
 *     C_e dT_e/dt = Q_in - m_c c_c (T_e - T_r)
 *     C_r dT_r/dt = m_c c_c (T_e - T_r) - eps m_a c_a (T_e - T_amb) - Q_out
 *   (eq. 2.36 as printed: eps on the coolant's inlet temperature, capped at
 *   the coolant's capacity rate, radiator_method 3, the configuration's
 *   default; a zeroed ht_air_params.method is 0, eps on T_r)
 *   with m_c from the pump speed (Appendix E.2 regression, clipped at 0) and
 *   m_a = rho_a A_front k_v w_fan (+ ram air, none in Test 1);
 *   PID controller, eq. (2.37), every period_s on e = T_e - T_ref, T_ref = 322 K,
 *   both valves commanded K_f (K_P e + K_I int e + K_D de/dt), with the
 *   bench's degF error scale, integrator limits and command floors.
 * Initial conditions: rotors at rest, load pressures 0, T_e = T_engine0_K,
 *   T_r = T_radiator0_K (304.5 K), Q_in = 12 kW from t = 0, T_amb = 302 K.
 * Solver: SUNDIALS CVODE, BDF with Newton and a dense direct solver, rtol and
 *   atol_scale from the configuration (ht_run_options_default otherwise), a
 *   stop time at every controller sample, restarts only when a command jumps
 *   by more than reinit_du_V.
 * Check: the same configuration assembled by ht_bench_build and run the same
 *   way must end at the same T_engine to 1e-9 relative.  Prints the end state
 *   and the Table 4.3 metrics; exit status 0 pass, 1 fail.
 *
 * usage: thesis_test1 [DURATION_S]   (default: duration_s, 2000 s)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "hydrotherm/hydrotherm.h"

/* A key of the default configuration (the program stops on a missing key:
 * the key table and this example disagree). */
static double key(const ht_config* c, const char* name) {
  double v;
  if (ht_config_get(c, name, &v) != HT_OK) {
    fprintf(stderr, "thesis_test1: no key '%s'\n", name);
    exit(2);
  }
  return v;
}

static ht_circuit_params circuit(const ht_config* c, const char* p_s, const char* D,
                                 const char* V_t) {
  ht_circuit_params p = {0};
  p.p_supply_Pa = key(c, p_s);
  p.x_max_m = key(c, "x_max_m");
  p.u_max_V = 10.0;
  p.Cd = key(c, "Cd");
  p.w_m = key(c, "w_m");
  p.rho_kgm3 = key(c, "rho_oil_kgm3");
  p.orifice_scale = key(c, "orifice_scale");
  p.dp_lam_Pa = key(c, "dp_lam_Pa");
  p.tau_valve_s = key(c, "tau_valve_s");
  p.D_m3_rad = key(c, D);
  p.R_i_Pa_s_m3 = key(c, "R_i_Pa_s_m3");
  p.V_t_m3 = key(c, V_t);
  p.beta_Pa = key(c, "beta_Pa");
  p.p_min_Pa = key(c, "p_min_Pa");
  p.R_cav_Pa_s_m3 = key(c, "R_cav_Pa_s_m3");
  p.p_L0_Pa = 0.0;
  p.valve_type = HT_VALVE_SERVO;
  p.tau_open_s = key(c, "tau_open_s");
  p.tau_close_s = key(c, "tau_close_s");
  return p;
}

/* Test 1 from components.  0 ok. */
static int build(ht_world* w, const ht_config* c) {
  const ht_rotor_params fan = {.J_kgm2 = key(c, "J_fan_kgm2"),
                               .B_Nms_rad = key(c, "B_fan_Nms_rad"),
                               .T_load_Nm = key(c, "T_load_fan_Nm"),
                               .J_hub_kgm2 = key(c, "J_hub_kgm2"),
                               .k_hub_Nm_rad = key(c, "k_hub_Nm_rad"),
                               .c_hub_Nms_rad = key(c, "c_hub_Nms_rad"),
                               .K_quad_Nms2 = key(c, "K_quad_fan_Nms2")};
  const ht_rotor_params pump = {.J_kgm2 = key(c, "J_pump_kgm2"),
                                .B_Nms_rad = key(c, "B_pump_Nms_rad"),
                                .T_load_Nm = key(c, "T_load_pump_Nm"),
                                .K_quad_Nms2 = key(c, "K_quad_pump_Nms2")};
  ht_rotor* rf = ht_rotor_add(w, "fan", &fan);
  ht_rotor* rp = ht_rotor_add(w, "pump", &pump);
  if (!rf || !rp) return -1;
  const ht_circuit_params cf = circuit(c, "p_supply_fan_Pa", "D_fan_m3_rad", "V_t_fan_m3");
  const ht_circuit_params cp = circuit(c, "p_supply_pump_Pa", "D_pump_m3_rad", "V_t_pump_m3");
  ht_circuit* kf = ht_circuit_add(w, "fan", rf, &cf);
  ht_circuit* kp = ht_circuit_add(w, "pump", rp, &cp);
  if (!kf || !kp) return -1;
  ht_node* ne = ht_node_add(w, "engine", key(c, "C_engine_JK"), key(c, "T_engine0_K"));
  ht_node* nr = ht_node_add(w, "radiator", key(c, "C_radiator_JK"), key(c, "T_radiator0_K"));
  if (!ne || !nr) return -1;
  /* the roles the controller and the metrics read */
  if (ht_world_bind_rotor(w, HT_ROLE_FAN, rf) || ht_world_bind_rotor(w, HT_ROLE_PUMP, rp) ||
      ht_world_bind_circuit(w, HT_ROLE_FAN, kf) || ht_world_bind_circuit(w, HT_ROLE_PUMP, kp) ||
      ht_world_bind_node(w, HT_ROLE_ENGINE, ne) || ht_world_bind_node(w, HT_ROLE_RADIATOR, nr))
    return -1;
  /* fields not named here are 0: no thermostat, ram air one for one */
  const ht_coolant_params cool = {.c_JkgK = key(c, "c_coolant_JkgK"),
                                  .gpm_per_rpm = key(c, "gpm_per_rpm"),
                                  .gpm_offset = key(c, "gpm_offset"),
                                  .rho_kgm3 = key(c, "rho_coolant_kgm3")};
  const ht_air_params air = {.eps = key(c, "eps"),
                             .c_JkgK = key(c, "c_air_JkgK"),
                             .rho_kgm3 = key(c, "rho_air_kgm3"),
                             .A_front_m2 = key(c, "A_front_m2"),
                             .k_v_m_per_rad = key(c, "k_v_m_per_rad"),
                             .method = (int)key(c, "radiator_method")};
  if (ht_coolant_loop_add(w, ne, nr, rp, &cool) || ht_radiator_air_add(w, nr, rf, &air) ||
      ht_heat_input_add(w, ne, key(c, "Q_in_W")) || ht_heat_loss_add(w, nr, key(c, "Q_out_W")))
    return -1;
  if (ht_world_schedule(w, "T_amb_K", 0.0, key(c, "T_amb_K")) ||
      ht_world_schedule(w, "v_ram_ms", 0.0, key(c, "v_ram_ms")) ||
      ht_world_schedule(w, "Q_in_W", 0.0, key(c, "Q_in_W")) ||
      ht_world_schedule(w, "u_fan_V", 0.0, key(c, "u_fan0_V")) ||
      ht_world_schedule(w, "u_pump_V", 0.0, key(c, "u_pump0_V")))
    return -1;
  ht_controller_params k = {0};
  k.mode = HT_CONTROL_PID;
  k.valve = HT_VALVE_SERVO;
  k.period_s = key(c, "period_s");
  k.K_f_fan = key(c, "K_f_fan");
  k.K_f_pump = key(c, "K_f_pump");
  k.K_P = key(c, "K_P");
  k.K_I = key(c, "K_I");
  k.K_D = key(c, "K_D");
  k.deriv_pole_rad_s = key(c, "deriv_pole_rad_s");
  k.error_scale = key(c, "error_scale");
  k.int_min = key(c, "int_min");
  k.int_max = key(c, "int_max");
  k.u_min_fan_V = key(c, "u_min_fan_V");
  k.u_min_pump_V = key(c, "u_min_pump_V");
  k.u_max_V = key(c, "u_max_V");
  k.T_ref_offset_K = key(c, "T_ref_offset_K");
  k.T_ref_amplitude_K = key(c, "T_ref_amplitude_K");
  k.T_ref_period_s = key(c, "T_ref_period_s");
  k.pwm_freq_Hz = key(c, "pwm_freq_Hz");
  k.duty_pump = key(c, "duty_pump");
  k.u_fan_amp_V = key(c, "u_fan_amp_V");
  k.u_pump_amp_V = key(c, "u_pump_amp_V");
  k.u_sine_freq_Hz = key(c, "u_sine_freq_Hz");
  return ht_controller_add(w, &k, NULL) ? -1 : 0;
}

/* Initializes and runs w to t_end; returns T_engine at the end (NAN on failure). */
static double run(ht_world* w, const ht_config* c, double t_end, ht_metrics* m) {
  ht_run_options o;
  ht_run_options_default(&o);
  o.rtol = key(c, "rtol");
  o.atol_scale = key(c, "atol_scale");
  o.reinit_du_V = key(c, "reinit_du_V");
  double T = NAN;
  if (ht_world_init(w, &o) != HT_OK || ht_world_run(w, t_end, NULL, NULL) != HT_OK ||
      ht_world_get(w, "T_engine_K", &T) != HT_OK || ht_world_get_metrics(w, m) != HT_OK) {
    fprintf(stderr, "thesis_test1: %s\n", ht_world_errmsg(w));
    return NAN;
  }
  return T;
}

int main(int argc, char** argv) {
  ht_config* c = ht_config_create();
  if (!c) return 1;
  const double t_end = argc > 1 ? atof(argv[1]) : key(c, "duration_s");
  if (!(t_end > 0)) {
    fprintf(stderr, "usage: thesis_test1 [DURATION_S > 0]\n");
    return 2;
  }
  ht_world* mine = ht_world_create();
  ht_world* ref = ht_world_create();
  ht_metrics mm, mr;
  if (!mine || !ref || build(mine, c) != 0) {
    fprintf(stderr, "thesis_test1: building the plant failed: %s\n",
            mine ? ht_world_errmsg(mine) : "out of memory");
    return 1;
  }
  if (ht_bench_build(ref, c, NULL) != HT_OK) {
    fprintf(stderr, "thesis_test1: ht_bench_build failed: %s\n", ht_world_errmsg(ref));
    return 1;
  }
  const double T_mine = run(mine, c, t_end, &mm);
  const double T_ref = run(ref, c, t_end, &mr);
  double fan = NAN, pump = NAN;
  ht_world_get(mine, "fan_rpm", &fan);
  ht_world_get(mine, "pump_rpm", &pump);
  printf("thesis Test 1 from components, %g s (hydrotherm %s)\n", t_end, ht_version());
  printf("  T_engine  %.12g K (ht_bench_build: %.12g K)\n", T_mine, T_ref);
  printf("  fan %.1f rpm, pump %.1f rpm\n", fan, pump);
  printf("  e_ss %.4f K, e_max %.4f K, P_avg %.3f W (Table 4.3: 0.15 K, 4.8 K, 159.13 W)\n",
         mm.ess_K, mm.emax_K, mm.pavg_W);
  const double rel = fabs(T_mine - T_ref) / fabs(T_ref);
  const int pass = isfinite(rel) && rel <= 1e-9;
  printf("  %s: relative difference %.3g (tolerance 1e-9)\n", pass ? "PASS" : "FAIL", rel);
  ht_world_free(&mine);
  ht_world_free(&ref);
  ht_config_free(&c);
  return pass ? 0 : 1;
}
