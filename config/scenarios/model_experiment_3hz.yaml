# The controller's own model under the experiment's conditions, 3 Hz: the maps engine (the
# plant the controller was designed on: same tables, inertia, load, delay law) with sensor noise
# (7 rpm sigma), the 0.02 s filters, the 0.9 deg stepper and the 50 ms delay; no model error.
# The easier problem: Fig. 11's test-stand run is the honest one.  Batches (Monte-Carlo) and the
# scalar/vector equality run on this engine.
/**/speed_reference:
  ros__parameters:
    frequency_hz: 3.0
/**/analysis:
  ros__parameters:
    title: "The controller's own model, experiment conditions: 3 Hz"
