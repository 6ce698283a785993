# Fig. 11, simulated: the paper's experiment, 3 Hz sine of +/-100 rpm about 3000 rpm, against
# the test-stand engine (scenarios/base/teststand.yaml), which the controller does not know;
# the paper's laws with its modified adaptation, 0.02 s filters, 0.9 deg stepper.
/**/speed_reference:
  ros__parameters:
    frequency_hz: 3.0
/**/analysis:
  ros__parameters:
    base: teststand
    title: "Simulated experiment, test-stand engine unknown to the controller: 3 Hz"
    figure: "11"
