# Figs. 7-8: adaptation of C_t and MAX with the modified laws (39), (41), simulation:
# the engine's C_t and MAX are 50 % above the controller's nominal model.
# Simulation conditions of section 3.3: known load, no model error, no delay,
# no sensor noise, no speed filter, a fine ideal actuator.
/**:
  ros__parameters:
    stepper:                          # a fine, fast ideal actuator (also the plant driver's
      step_deg: 0.01                  # plausibility limit: one place, /**)
      max_rate_deg_s: 9000.0
    speed_filter_time_constant_s: 0.0
/**/engine_plant:
  ros__parameters:
    duration_s: 15.0
    plant:
      ct: 1.5
      max_kg_s: 0.27
      fuel_delay_s: 0.0
      delay_cycles: 0.0
      plate_rate_deg_s: 9000.0
    noise:
      speed_rpm: 0.0
      pressure_pa: 0.0
      flow_kg_s: 0.0
/**/manifold_surface:
  ros__parameters:
    mass_filter_time_constant_s: 0.0  # no noise to filter: backward difference for mdot_a_des
/**/adaptation:
  ros__parameters:
    ct:
      law: modified
    max:
      law: modified
/**/speed_surface:
  ros__parameters:
    time_advance:
      mode: none
/**/analysis:
  ros__parameters:
    title: "Parameter adaptation, modified laws, simulation"
    figure: "7-8"
    settle_time_s: 5.0
