# Load disturbance: constant 3000 rpm, the dynamometer load steps +20 N m at 2 s and
# back at 6 s, unknown to the controller; C_t adaptation (modified law) absorbs it.
# Without adaptation the speed surface settles at S1 = dT/(J_e*lambda1)
# = 20/(0.35*10) = 5.7 rad/s = 55 rpm.
/**/engine_plant:
  ros__parameters:
    load:
      step_times_s: [2.0, 6.0]
      step_torques_nm: [20.0, -20.0]
/**/speed_reference:
  ros__parameters:
    profile: constant
/**/adaptation:
  ros__parameters:
    ct:
      law: modified
/**/analysis:
  ros__parameters:
    title: "Load steps of 20 N m, C_t adaptation on, experiment conditions"
    settle_time_s: 1.0
