# open_loop_sine_poppet.yaml -- the poppet valves driven open loop: the fan's
# duty follows (5 + 3 sin(2 pi t/60 s)) V / 10 V through the 1 Hz PWM drive,
# the pump's valves open; 12 kW heat input.
name: open_loop_sine_poppet
description: "open loop, poppet valves: fan duty 0.5 + 0.3 sin(2 pi t/60 s), pump valves open, 12 kW"
duration_s: 300
valve: poppet
control: open_loop
u_fan0_V: 5
u_fan_amp_V: 3
u_sine_freq_Hz: 0.0166666666667
