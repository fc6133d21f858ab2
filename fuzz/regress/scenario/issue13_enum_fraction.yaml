duration_s: 10
valve: 0.5
params:
  control: 1.5
