# Fig. 12 with a sharp step: 2850 -> 3150 rpm at once, against the test-stand engine.  The
# reference guard of the speed surface (reference.max_accel_rpm_s 4000, max_jerk_rpm_s2 1e5)
# turns the 300 rpm jump into a trajectory the engine can follow (about 0.1 s); the guard is
# this project's smoothing, the paper's being its 0.02 s filters.  A raw step through eq (22)
# instead makes the n^2/2 spike (see the report and tests/test_control.py).
/**/engine_plant:
  ros__parameters:
    duration_s: 4.0
    initial_speed_rpm: 2850.0
/**/speed_reference:
  ros__parameters:
    profile: step
    step:
      initial_rpm: 2850.0
      final_rpm: 3150.0
      time_s: 1.5
      duration_s: 0.0
/**/analysis:
  ros__parameters:
    base: teststand
    title: "Simulated experiment, test-stand engine unknown to the controller: sharp step"
    figure: "12 (sharp step)"
