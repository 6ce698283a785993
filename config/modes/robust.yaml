# The robust additions of the speed surface (beyond the paper; each is off by default, and off
# reproduces the paper's law): the inertia identified from the engine's own response
# (instrumental-variable gradient) and the time advance adapted against the reference's jerk;
# Use: `python -m throttle_bringup.run SCENARIO --params-file config/modes/robust.yaml`, or
# `ros2 launch throttle_bringup throttle_graph.launch.py params_file:=...`.
/**/speed_surface:
  ros__parameters:
    robust:
      inertia_gain: 1.0         # gamma_J [kg m^2/s]: J_hat settles within about 2 s at 1-3 Hz
      advance_gain: 0.00002     # gamma_t [s^2/rad]: the advance moves about 15 ms in 5 s
# and the C_t adaptation's rate scaled by (Ct_hat/C_t nominal)^2 (throttle_core/adaptation.py):
# the paper's law rings up with the speed loop when C_t is 50 % low.
/**/adaptation:
  ros__parameters:
    ct:
      scale_invariant: true
