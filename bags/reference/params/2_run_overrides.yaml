/**/adaptation:
  ros__parameters:
    use_sim_time: true
/**/engine_plant:
  ros__parameters:
    duration_s: 2.0
    lockstep: true
    start_subscribers: 7
    use_sim_time: false
/**/manifold_surface:
  ros__parameters:
    use_sim_time: true
/**/recorder:
  ros__parameters:
    bag_path: bags/reference/bag
    storage: mcap
    use_sim_time: true
/**/sensor_filters:
  ros__parameters:
    use_sim_time: true
/**/speed_reference:
  ros__parameters:
    use_sim_time: true
/**/speed_surface:
  ros__parameters:
    use_sim_time: true
