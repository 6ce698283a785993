# Figs. 13-14, simulated: adaptation with the original laws against the test-stand engine
# (scenarios/base/teststand.yaml), 1 Hz sine; its torque and throttle flow are scaled 1.5 x
# on top of its own differences from the controller's model (C_t and MAX 50 % above nominal).
/**/engine_plant:
  ros__parameters:
    duration_s: 15.0
    plant:
      ct: 1.5
      max_kg_s: 0.27
/**/adaptation:
  ros__parameters:
    ct:
      law: original
    max:
      law: original
/**/analysis:
  ros__parameters:
    base: teststand
    title: "Simulated experiment: parameter adaptation, original laws, test-stand engine"
    figure: "13-14 (original)"
    settle_time_s: 5.0
