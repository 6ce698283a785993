# The test-stand engine (throttle_core.teststand): the plant of the simulated experiments,
# Figs 9-14.  Built from physics, not from the controller's tables: isentropic throttle flow,
# its own volumetric and indicated efficiency and friction, manifold temperature dynamics,
# cylinder-event torque, a two-inertia dynamometer with a lagging absorber, a tooth-timing
# speed sensor (20 rpm peak), a stepper that loses steps.  The controller keeps its own model
# (the maps, J_e 0.35 kg m^2, t_d = 10 ms + one engine cycle) and is told none of this;
# `python -m throttle_core.teststand` prints how far apart the two are.
/**/engine_plant:
  ros__parameters:
    engine: teststand
    plant:
      inertia_kg_m2: 0.38       # engine 0.16 + dynamometer 0.22; the controller assumes 0.35
    noise:
      speed_rpm: 0.0            # the tooth sensor (teststand.speed_noise_rpm) has its own
# The paper's adaptation laws in their modified form, as its experiments ran them.
/**/adaptation:
  ros__parameters:
    ct:
      law: modified
    max:
      law: modified
# --- calibrated on the test stand by tools/calibrate_teststand.py, not by hand ---
/**/pi_controller:
  ros__parameters:
    feedforward: true
    ki_deg_per_rpm_s: 0.03684
    kp_deg_per_rpm: 0.009865
    time_advance_s: 0.09
/**/speed_surface:
  ros__parameters:
    time_advance:
      extra_s: 0.0025
# --- end of calibration ---
