# Defaults of every node: the paper's "experiment" conditions (section 6).
# ROS parameter-file format: pass it to each node with --params-file, then a
# scenario file from scenarios/ that names only what it changes.
# Units: SI, except rpm and degrees where a name says so.
/**:
  ros__parameters:
    sample_period_s: 0.012            # paper: 12 ms loop (83.3 Hz)
    maps_file: ""                     # "" = engine_maps/v6_3800.yaml
    speed_filter_time_constant_s: 0.02  # paper: 0.02 s first-order filter on speed
    model:                            # the controller's nominal engine model
      inertia_kg_m2: 0.35
      load_torque_nm: 67.7            # paper: dynamometer load
      ct: 1.0
      max_kg_s: 0.18

/**/engine_plant:
  ros__parameters:
    duration_s: 10.0
    lockstep: true
    seed: 1
    initial_speed_rpm: 3000.0
    plant:                            # the plant's truth
      ct: 1.0
      max_kg_s: 0.18
      inertia_kg_m2: 0.35
      fuel_delay_s: 0.01              # t_d = 10 ms + one cycle: 50 ms at 3000 rpm,
      delay_cycles: 1.0               # 70 ms with the 20 ms filter lag (paper)
    load:
      torque_nm: 67.7
    noise:
      speed_rpm: 7.0                  # paper's 20 rpm noise level read as 3 sigma
      pressure_pa: 100.0

/**/speed_reference:
  ros__parameters:
    profile: sine
    mean_rpm: 3000.0
    amplitude_rpm: 100.0
    frequency_hz: 1.0
    preview_horizon_s: 0.12           # covers the advance (<= 0.1 s above 1500 rpm)

/**/speed_surface:
  ros__parameters:
    lambda1: 10.0                     # paper
    time_advance:
      mode: preview
      fuel_delay_s: 0.01
      delay_cycles: 1.0
      extra_s: 0.018                 # m_a_des filter lag; 0.018 measured best (see README)

/**/manifold_surface:
  ros__parameters:
    lambda2: 80.0                     # paper
    mass_filter_time_constant_s: 0.02 # paper
    form: modified
    stepper:
      step_deg: 0.9                   # paper
      max_rate_deg_s: 900.0           # paper

/**/adaptation:
  ros__parameters:
    ct:
      law: "off"
    max:
      law: "off"

/**/recorder:
  ros__parameters:
    # a sequence of complete bags, each closed after 10 s: a SIGKILL loses at most the open one
    split_duration_s: 10.0

/**/analysis:
  ros__parameters:
    settle_time_s: 1.0

/**/pi_controller:
  ros__parameters:
    # Baseline tuned by `tools/tune_pi_baseline.py --no-feedforward --worst`
    # (grid search, the worst RMS over the 1/2/3 Hz and step experiment
    # scenarios: 91 rpm).  With the static-map feedforward of T_L + J_e*wdot_des
    # the worst case was worse (104 rpm): without delay compensation the
    # feedforward arrives 70 ms late, out of phase at 2-3 Hz.
    kp_deg_per_rpm: 0.0126
    ki_deg_per_rpm_s: 0.01
    feedforward: false
