# open_loop_sine.yaml -- both servo valves driven open loop by 5 + 3 sin(2 pi t) V
# (the Figure 3.6 command of the lag study), with the thesis bench's 12 kW
# heat input: the engine warms while fan and pump follow the 1 Hz sine.
name: open_loop_sine
description: "open loop: 5 + 3 sin(2 pi t) V on both servo valves, 12 kW"
duration_s: 300
valve: servo
control: open_loop
u_fan0_V: 5
u_pump0_V: 5
u_fan_amp_V: 3
u_pump_amp_V: 3
u_sine_freq_Hz: 1
