# The robust additions of the speed surface (beyond the paper; each is off by default, and off
# reproduces the paper's law): the inertia identified from the engine's own response
# (instrumental-variable gradient), the time advance adapted against the reference's jerk and
# the direction-dependent advance (the larger of the demands a lead apart), with a lower lambda1;
# Use: `python -m throttle_bringup.run SCENARIO --params-file config/modes/robust.yaml`, or
# `ros2 launch throttle_bringup throttle_graph.launch.py params_file:=...`.
/**/speed_surface:
  ros__parameters:
    lambda1: 7.0                # below the paper's 10: the 50 ms loop delay's phase margin on the
                                # test stand (README, robust additions: 10 against 7 measured)
    robust:
      inertia_gain: 1.0         # gamma_J [kg m^2/s]: J_hat settles within about 2 s at 1-3 Hz
      advance_gain: 0.00002     # gamma_t [s^2/rad]: the advance moves about 15 ms in 5 s
      air_path_lead_s: 0.025    # a falling charge reaches the torque ~30 ms before a rising one
# and the C_t adaptation's rate scaled by (Ct_hat/C_t nominal)^2 (throttle_core/adaptation.py):
# the paper's law rings up with the speed loop when C_t is 50 % low.
/**/adaptation:
  ros__parameters:
    ct:
      scale_invariant: true
