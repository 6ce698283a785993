# Fig. 10: sliding control of the engine, 2 Hz sine, experiment conditions
# (sensor noise, 0.02 s filters, 0.9 deg stepper, 70 ms delay), no parameter error.
/**/speed_reference:
  ros__parameters:
    frequency_hz: 2.0
/**/analysis:
  ros__parameters:
    title: "Sliding control of an actual engine: 2 Hz, experiment"
    figure: "10"
