# Fig. 11: sliding control of the engine, 3 Hz sine, experiment conditions
# (sensor noise, 0.02 s filters, 0.9 deg stepper, 70 ms delay), no parameter error.
/**/speed_reference:
  ros__parameters:
    frequency_hz: 3.0
/**/analysis:
  ros__parameters:
    title: "Sliding control of an actual engine: 3 Hz, experiment"
    figure: "11"
