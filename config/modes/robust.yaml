# The robust additions of the speed surface (beyond the paper; each is off by default, and off
# reproduces the paper's law): the inertia identified from the engine's own response
# (instrumental-variable gradient), the advance identified beside it, the direction-dependent
# advance (the larger of the demands a lead apart), with a lower lambda1.
# Use: `python -m throttle_bringup.run SCENARIO --params-file config/modes/robust.yaml`, or
# `ros2 launch throttle_bringup throttle_graph.launch.py params_file:=...`.
# Chosen on the test stand over 40 seeds of 2 and 3 Hz +/-100 rpm (README, robust additions).
/**/speed_surface:
  ros__parameters:
    lambda1: 7.0                # below the paper's 10: the 50 ms loop delay's phase margin on the
                                # test stand (with 10: 3 Hz up to 20.2 rpm over 20 seeds, delay
                                # -10 ms 23 over 4; with 7: 15.6 and 18)
    robust:
      inertia_gain: 0.5         # gamma_J [kg m^2/s]: J_hat half-way in 0.7-1.0 s at 2-3 Hz, then
                                # wandering 1.0-1.8 % (1.0: 0.65-0.77 s, 1.8-3.1 %, and 2 Hz
                                # past 20 rpm on 4 of 40 seeds)
      advance_gain: 1.0         # gamma_t [1/s]: the advance identified from the engine's response
                                # (the same equation error, the reference's jerk its instrument);
                                # delay +10 ms at 3 Hz: 27.7 -> 20.9 rpm worst peak over 10 seeds,
                                # RMS 10.5 -> 5.8 (0.7, 1.5, 2.0: within the seeds' spread)
      ident_lag_s: 0.004        # the estimates read the torque 4 ms beyond the advance: where the
                                # equation error's jerk part crosses zero on the test stand as
                                # calibrated (3.75-4.5 ms; 3, 3.5, 5 ms: within the spread)
      air_path_lead_s: 0.02     # a falling charge reaches the torque ~30 ms before a rising one
# and the C_t adaptation's rate scaled by (Ct_hat/C_t nominal)^2 (throttle_core/adaptation.py):
# the paper's law rings up with the speed loop when C_t is 50 % low.
/**/adaptation:
  ros__parameters:
    ct:
      scale_invariant: true
# The stepper's pull-out learned from the throttle position sensor (throttle_core/actuator.py,
# StepLossMonitor): the test stand's stepper loses steps beyond its pull-out, unknown to the
# controller, and with J_e 30 % high at 3 Hz they pile up to 28 deg in 60 s (peaks 40-66 rpm,
# the MAX estimate down to a third to take them up). Three quarters of a step: the sensor
# of the test stand reads the plate exactly; set it above a real sensor's error.
/**/manifold_surface:
  ros__parameters:
    step_loss:
      tolerance_deg: 0.675
