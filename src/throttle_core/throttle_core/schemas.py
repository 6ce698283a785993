"""The parameter schema of every node of the graph (one source for nodes and simulator).

Shared parameters (sample period, maps file, the controller's nominal model)
are defined once here and listed in each schema that uses them; in the YAML
files they live in the ``/**`` section, which ROS applies to every node.
"""
from __future__ import annotations

from .parameters import Param, Schema

# ------------------------------------------------------------------ shared
SAMPLE_PERIOD = Param("sample_period_s", 0.012, "Control and sampling period [s] (paper: 12 ms)",
                      low=0.001, high=0.1, read_only=True)
MAPS_FILE = Param("maps_file", "", "Engine map YAML; empty: the packaged 3.8 L V6 maps",
                  read_only=True)
SPEED_TAU = Param("speed_filter_time_constant_s", 0.02,
                  "Time constant of the first-order speed filter [s] (paper: 0.02)",
                  low=0.0, high=0.5, read_only=True)
MODEL_INERTIA = Param("model.inertia_kg_m2", 0.35, "Controller's engine+dyno inertia J_e [kg m^2]",
                      low=0.01, high=20.0, open_low=True)
MODEL_LOAD = Param("model.load_torque_nm", 67.7, "Controller's load torque T_L [N m] (paper: 67.7)",
                   low=-500.0, high=1000.0)
MODEL_CT = Param("model.ct", 1.0, "Controller's nominal torque constant C_t [1]",
                 low=0.05, high=10.0, read_only=True)
MODEL_MAX = Param("model.max_kg_s", 0.18, "Controller's nominal throttle MAX [kg/s]",
                  low=0.001, high=2.0, read_only=True)
WATCHDOG = Param("watchdog.timeout_periods", 2.5, "An input whose last sample is older than "
                 "this many periods is stale; 2.5 puts the safe command within 3 periods of the "
                 "fault while tolerating 18 ms of extra latency", low=1.0, high=100.0)

ENGINE_PLANT = Schema("engine_plant", (
    SAMPLE_PERIOD, MAPS_FILE, WATCHDOG,
    Param("substeps", 6, "RK4 integration steps per sample period", low=1, high=100, read_only=True),
    Param("duration_s", 10.0, "Run length [s]; 0 runs until stopped", low=0.0, high=1e6),
    Param("lockstep", True, "Advance to the next sample only when the throttle command "
          "for this one has arrived (sim time, deterministic)", read_only=True),
    Param("lockstep_timeout_s", 2.0, "Wall time to wait for the throttle in lock-step "
          "before the plant applies the safe throttle [s]", low=0.01, high=60.0),
    Param("start_nodes", "", "Comma-separated nodes that must report their inputs connected "
          "(on /diagnostics) before the first sample; empty: start at once", read_only=True),
    Param("seed", 1, "Seed of the sensor noise", low=0, high=2 ** 31 - 1, read_only=True),
    Param("initial_speed_rpm", 3000.0, "Initial engine speed, in equilibrium [rpm]",
          low=300.0, high=6500.0, read_only=True),
    Param("plant.ct", 1.0, "True torque constant C_t [1]", low=0.05, high=10.0),
    Param("plant.max_kg_s", 0.18, "True throttle MAX [kg/s]", low=0.001, high=2.0),
    Param("plant.inertia_kg_m2", 0.35, "True engine+dyno inertia [kg m^2]", low=0.01, high=20.0),
    Param("plant.temperature_k", 300.0, "Manifold air temperature [K]", low=200.0, high=400.0),
    Param("plant.fuel_delay_s", 0.01, "Fuelling part of the throttle-to-torque delay [s]",
          low=0.0, high=0.2),
    Param("plant.delay_cycles", 1.0, "Transport delay in engine cycles (4*pi/w each)",
          low=0.0, high=5.0),
    Param("plant.plate_rate_deg_s", 900.0, "Plate slew rate [deg/s] (paper: 900)",
          low=1.0, high=10000.0),
    Param("load.torque_nm", 67.7, "Dynamometer load [N m] (paper: 67.7)", low=-500.0, high=1000.0),
    Param("load.step_times_s", [], "Times of load steps [s]"),
    Param("load.step_torques_nm", [], "Size of each load step [N m]"),
    Param("load.speed_coefficient_nm_s_rad", 0.0, "Speed-dependent load slope [N m per rad/s]",
          low=-10.0, high=10.0),
    Param("load.speed_ref_rpm", 3000.0, "Speed at which the speed-dependent part is zero [rpm]",
          low=0.0, high=10000.0),
    Param("noise.speed_rpm", 7.0, "Speed sensor noise, 1 sigma [rpm] (paper's 20 rpm as 3 sigma)",
          low=0.0, high=200.0),
    Param("noise.pressure_pa", 100.0, "Manifold pressure sensor noise, 1 sigma [Pa]",
          low=0.0, high=10000.0),
    Param("noise.temperature_k", 0.0, "Manifold temperature sensor noise, 1 sigma [K]",
          low=0.0, high=20.0),
    Param("noise.flow_kg_s", 0.0005, "Throttle-body air flow sensor noise, 1 sigma [kg/s]",
          low=0.0, high=0.1),
    Param("fault.kind", "none", "Sensor fault to inject (the fault campaign)",
          choices=("none", "nan_speed", "pressure_out_of_range", "stale_sensors",
                   "out_of_order_stamps")),
    Param("fault.start_s", 1.0, "When the injected fault starts [s of run time]", low=0.0, high=1e6),
    Param("fault.duration_s", 0.5, "How long it lasts [s]", low=0.0, high=1e6),
), rules=(lambda v: None if len(v["load.step_times_s"]) == len(v["load.step_torques_nm"])
          else "load.step_times_s and load.step_torques_nm need the same length",))

SENSOR_FILTERS = Schema("sensor_filters", (SAMPLE_PERIOD, MAPS_FILE, SPEED_TAU, WATCHDOG))

SPEED_REFERENCE = Schema("speed_reference", (
    SAMPLE_PERIOD,
    Param("profile", "sine", "Reference shape", choices=("sine", "step", "table", "constant")),
    Param("mean_rpm", 3000.0, "Sine mean / constant speed [rpm]", low=300.0, high=6500.0),
    Param("amplitude_rpm", 100.0, "Sine amplitude [rpm]", low=0.0, high=3000.0),
    Param("frequency_hz", 1.0, "Sine frequency [Hz]", low=0.0, high=20.0),
    Param("ramp_in_s", 0.5, "Sine amplitude ramp-in time [s]", low=0.0, high=60.0),
    Param("step.initial_rpm", 2850.0, "Step start speed [rpm]", low=300.0, high=6500.0),
    Param("step.final_rpm", 3150.0, "Step end speed [rpm]", low=300.0, high=6500.0),
    Param("step.time_s", 1.0, "Step time [s]", low=0.0, high=1e6),
    Param("step.duration_s", 0.3, "Step blend duration (minimum jerk) [s]", low=0.0, high=60.0),
    Param("table.times_s", [0.0], "Table reference times [s], increasing"),
    Param("table.speeds_rpm", [3000.0], "Table reference speeds [rpm]"),
    Param("preview_horizon_s", 0.24, "How far ahead the published preview reaches [s]",
          low=0.0, high=2.0),
), rules=(lambda v: None if len(v["table.times_s"]) == len(v["table.speeds_rpm"])
          else "table.times_s and table.speeds_rpm need the same length",))

SPEED_SURFACE = Schema("speed_surface", (
    SAMPLE_PERIOD, MAPS_FILE, SPEED_TAU, MODEL_INERTIA, MODEL_LOAD, MODEL_CT, WATCHDOG,
    Param("lambda1", 10.0, "Speed surface gain lambda1 [1/s] (paper: 10)", low=0.0, high=200.0,
          open_low=True),
    Param("filter_reference", True, "Filter the reference like the speed before forming S1"),
    Param("time_advance.mode", "preview", "Advance of wdot_des: none, extrapolate (eq 22), preview",
          choices=("none", "extrapolate", "preview")),
    Param("time_advance.fuel_delay_s", 0.01, "Advance model: fuelling delay [s]", low=0.0, high=0.2),
    Param("time_advance.delay_cycles", 1.0, "Advance model: engine cycles", low=0.0, high=5.0),
    Param("time_advance.extra_s", 0.02, "Advance model: extra lag of filters and manifold [s]",
          low=-0.1, high=0.2),
))

MANIFOLD_SURFACE = Schema("manifold_surface", (
    SAMPLE_PERIOD, MAPS_FILE, MODEL_MAX, WATCHDOG,
    Param("lambda2", 80.0, "Manifold surface gain lambda2 [1/s] (paper: 80)", low=0.0, high=1000.0,
          open_low=True),
    Param("mass_filter_time_constant_s", 0.02, "Filter on m_a_des [s] (paper: 0.02)",
          low=0.0, high=0.5, read_only=True),
    Param("form", "modified", "Surface form: modified (eq 17) or plain (eq 13)",
          choices=("modified", "plain")),
    Param("pri_floor", 0.05, "Floor on PRI in the TC inversion", low=0.001, high=1.0),
    Param("stepper.step_deg", 0.9, "Stepper step [deg] (paper: 0.9)", low=0.0001, high=10.0,
          read_only=True),
    Param("stepper.max_rate_deg_s", 900.0, "Stepper rate [deg/s] (paper: 900)", low=1.0,
          high=10000.0, read_only=True),
    Param("stepper.min_deg", 0.926, "Closed plate stop [deg]", low=0.0, high=90.0, read_only=True),
    Param("stepper.max_deg", 79.56, "Open plate stop [deg]", low=0.0, high=90.0, read_only=True),
    Param("safe_angle_deg", 0.926, "Safe plate position on a fault [deg]", low=0.0, high=90.0,
          read_only=True),
), rules=(lambda v: None if v["stepper.min_deg"] < v["stepper.max_deg"]
          else "stepper.min_deg must be below stepper.max_deg",
          lambda v: None if v["stepper.min_deg"] <= v["safe_angle_deg"] <= v["stepper.max_deg"]
          else "safe_angle_deg must lie between the plate stops"))

ADAPTATION = Schema("adaptation", (
    SAMPLE_PERIOD, MODEL_INERTIA, MODEL_LOAD, MODEL_CT, MODEL_MAX, WATCHDOG,
    Param("ct.law", "off", "C_t adaptation: off, original (eq 32), modified (eq 39)",
          choices=("off", "original", "modified")),
    Param("ct.gain", 5e-4, "a1 of eqs (32)/(39) [s^2/rad^2]", low=0.0, high=1.0),
    Param("ct.min_ratio", 0.3, "Lower projection bound, fraction of nominal", low=0.01, high=1.0),
    Param("ct.max_ratio", 2.0, "Upper projection bound, fraction of nominal", low=1.0, high=10.0),
    Param("max.law", "off", "MAX adaptation: off, original (eq 38), modified (eq 41)",
          choices=("off", "original", "modified")),
    Param("max.gain", 2500.0, "a2 of eqs (38)/(41) [1/(kg s)]", low=0.0, high=1e7),
    Param("max.min_ratio", 0.3, "Lower projection bound, fraction of nominal", low=0.01, high=1.0),
    Param("max.max_ratio", 2.0, "Upper projection bound, fraction of nominal", low=1.0, high=10.0),
    Param("max.average_time_constant_s", 1.0, "Averaging of mdot_ai_des for eq (41) [s]",
          low=0.01, high=100.0),
))

PI_CONTROLLER = Schema("pi_controller", (
    SAMPLE_PERIOD, MAPS_FILE, MODEL_LOAD, MODEL_MAX, MODEL_INERTIA, WATCHDOG,
    Param("kp_deg_per_rpm", 0.05, "Proportional gain [deg of plate per rpm of error]",
          low=0.0, high=10.0),
    Param("ki_deg_per_rpm_s", 0.5, "Integral gain [deg per rpm s]", low=0.0, high=100.0),
    Param("feedforward", True, "Add the static-map plate angle of T_L + J_e*wdot_des at w_des"),
    Param("temperature_k", 300.0, "Nominal manifold temperature for the feedforward [K]",
          low=200.0, high=400.0),
))

ANALYSIS = Schema("analysis", (
    Param("title", "", "Scenario title"),
    Param("figure", "", "The paper's figure(s) this scenario reproduces"),
    Param("settle_time_s", 1.0, "Metrics ignore the first settle_time_s of the run [s]",
          low=0.0, high=1e6),
    Param("controller", "sliding", "Controller of the offline run", choices=("sliding", "pi")),
))

SCHEMAS = {s.node: s for s in (ENGINE_PLANT, SENSOR_FILTERS, SPEED_REFERENCE, SPEED_SURFACE,
                               MANIFOLD_SURFACE, ADAPTATION, PI_CONTROLLER, ANALYSIS)}
