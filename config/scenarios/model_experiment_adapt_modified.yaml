# Adaptation on the controller's own model under the experiment's conditions, 1 Hz, modified
# laws: the maps engine with C_t and MAX 50 % above the controller's nominal values (the
# setting of Figs 13-14 without the test stand's other differences).  The Monte-Carlo campaign
# scatters its truth around this.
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
    title: "Adaptation, modified laws, the controller's own model with C_t and MAX +50 %"
    settle_time_s: 5.0
