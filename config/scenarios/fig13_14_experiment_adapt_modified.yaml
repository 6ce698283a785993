# Figs. 13-14: adaptation under experiment conditions, modified laws (39), (41), 1 Hz sine:
# the engine's C_t and MAX are 50 % above the controller's nominal model.
/**/engine_plant:
  ros__parameters:
    duration_s: 15.0
    plant:
      ct: 1.5
      max_kg_s: 0.27
/**/adaptation:
  ros__parameters:
    ct:
      law: modified
    max:
      law: modified
/**/analysis:
  ros__parameters:
    title: "Parameter adaptation, modified laws, experiment"
    figure: "13-14 (modified)"
    settle_time_s: 5.0
