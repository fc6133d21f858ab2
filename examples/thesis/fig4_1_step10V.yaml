# fig4_1_step10V.yaml -- Frick (2007), Figures 4.1-4.3: a 10 V step on the
# servo-solenoid valve's coil at 13.79 MPa supply, with the linearized
# electro-hydraulic valve model (solenoid circuit eq. 2.1, solenoid force 2.2,
# flow forces 2.3-2.4, spool 2.5; Table 4.1 and the linearized-model M-file).
#
# In the coupled plant the valve drives the fan circuit: its spool, scaled so
# that 10 V against the spring alone opens x_max, feeds the orifice law (2.34)
# of the reduced model, and the fan motor and rotor are the thesis bench's.
# The thesis's Figures 4.1-4.3 come from the stand-alone linearized model
# (linear flow law 2.7, Table 4.1's motor); hy_servo_linear reproduces those
# (tests/test_servo_linear.c: spool 3.692 mm against 3.69 mm, motor ports
# +-1227 kPa about half supply against +-1200 kPa).  Results carry
# x_spool_m and i_solenoid_A.
name: fig4_1_step10V
description: "10 V coil step at 13.79 MPa with the electro-hydraulic valve (Figures 4.1-4.3)"
duration_s: 5
period_s: 0.001
control: open_loop
u_fan0_V: 10
u_pump0_V: 0
Q_in_W: 0
params:
  servo_model: 1
  p_supply_fan_Pa: 13.79e6
