# Fig. 4: the time-advanced law (eq 22 extrapolation) on the delayed plant, 1 Hz.
# Simulation with the plant delay of section 4 (10 ms + one engine cycle:
# 50 ms at 3000 rpm, 70 ms with the 20 ms filter lag), no noise, ideal actuator.
/**:
  ros__parameters:
    stepper:                          # a fine, fast ideal actuator (also the plant driver's
      step_deg: 0.01                  # plausibility limit: one place, /**)
      max_rate_deg_s: 9000.0
/**/engine_plant:
  ros__parameters:
    plant:
      plate_rate_deg_s: 9000.0
    noise:
      speed_rpm: 0.0
      pressure_pa: 0.0
      flow_kg_s: 0.0
/**/speed_surface:
  ros__parameters:
    time_advance:
      mode: extrapolate
/**/analysis:
  ros__parameters:
    title: "Actual plant: time delay is considered, simulation"
    figure: "4"
