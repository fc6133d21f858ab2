T_load_pump_Nm: 10
T_load_fan_Nm: 100
