# test01_quadratic_loads.yaml -- Test 1 with aerodynamic (quadratic) fan and
# pump loads instead of the M-file's viscous damping.  Beyond the thesis.
#
# The M-file's linear damping B was tuned at one point, the 8 V step (fan
# 955 rpm at 2.865 MPa, pump 1290 rpm at 1.267 MPa).  A fan and a centrifugal
# pump absorb a torque that grows with the square of speed, so a linear law
# tuned at 955 rpm overstates the load pressure at part speed: at 600 rpm it
# gives 1.80 MPa where a quadratic law gives 1.13 MPa, close to the fan load
# pressures of Figure A.1.  K = D_m p_L / omega^2 at the 8 V point:
#   fan  1.854e-6 m^3/rad * 2.865e6 Pa / (100.04 rad/s)^2 = 5.31e-4 N.m.s^2
#   pump 1.012e-6 m^3/rad * 1.267e6 Pa / (135.05 rad/s)^2 = 7.03e-5 N.m.s^2
# so the 8 V step is reproduced unchanged (tests/test_plant.c checks it).
name: test01_quadratic_loads
description: "Test 1 with quadratic fan and pump loads calibrated at the 8 V step"
duration_s: 2000
params:
  B_fan_Nms_rad: 0
  K_quad_fan_Nms2: 5.31e-4
  B_pump_Nms_rad: 0
  K_quad_pump_Nms2: 7.03e-5
