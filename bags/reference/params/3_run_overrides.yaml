/**/adaptation:
  ros__parameters:
    use_sim_time: true
/**/engine_plant:
  ros__parameters:
    duration_s: 2.0
    start_nodes: sensor_filters,speed_reference,speed_surface,manifold_surface,adaptation,recorder
    use_sim_time: true
/**/lifecycle_manager:
  ros__parameters:
    node_names: manifold_surface,engine_plant
    use_sim_time: true
/**/manifold_surface:
  ros__parameters:
    use_sim_time: true
/**/recorder:
  ros__parameters:
    bag_path: /tmp/refbag/bag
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
