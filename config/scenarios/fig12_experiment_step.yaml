# Fig. 12, simulated: a speed step against the test-stand engine (scenarios/base/teststand.yaml).
# 2850 -> 3150 rpm blended over 0.3 s (minimum jerk): peak acceleration
# 1.875*31.4 rad/s / 0.3 s = 196 rad/s^2, i.e. 69 N m on top of the 67.7 N m load,
# well inside the engine's 250 N m at 3000 rpm.  fig12_experiment_sharp_step is the same step
# without the blend.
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
      duration_s: 0.3
/**/analysis:
  ros__parameters:
    base: teststand
    title: "Simulated experiment, test-stand engine unknown to the controller: step"
    figure: "12"
