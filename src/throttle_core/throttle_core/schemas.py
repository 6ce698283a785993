"""The parameter schema of every node of the graph: one declaration for nodes, simulator and docs.

Parameters used by more than one node (sample period, maps file, the
controller's nominal model, the adaptation's bounds, the stepper, the
watchdog, the stamp tolerance, real-time settings) are declared once here as
module constants and listed in each schema that uses them; in the YAML files
they live in the ``/**`` section, which ROS applies to every node that
declares them.  ``config/defaults.yaml`` is generated from these schemas
(``tools/generate_defaults.py``; a test checks the two agree value by value).

Read-only parameters are fixed at start: structure (sample period, maps),
timing and safety (watchdog, stamp tolerance, reference limits, stepper
stops, the safe angle).  The rest can be changed on a running node.
"""

from __future__ import annotations

from .parameters import Param, Schema

#: Sensor faults the plant can inject (the fault campaign).
FAULT_KINDS = ("none", "nan_speed", "pressure_out_of_range", "stale_sensors", "out_of_order_stamps")

# ------------------------------------------------------------------ shared
#: The paper's control period, 12 ms (83.3 Hz): the default of every period in the project.
SAMPLE_PERIOD_S = 0.012
SAMPLE_PERIOD = Param(
    "sample_period_s",
    SAMPLE_PERIOD_S,
    "Control and sampling period [s] (paper: 12 ms)",
    low=0.001,
    high=0.1,
    read_only=True,
)
MAPS_FILE = Param(
    "maps_file",
    "",
    "Engine map YAML of the controller's model, absolute or "
    "relative to the config folder; empty: engine_maps/v6_3800.yaml",
    read_only=True,
)
SPEED_TAU = Param(
    "speed_filter_time_constant_s",
    0.02,
    "Time constant of the first-order speed filter [s] (paper: 0.02)",
    low=0.0,
    high=0.5,
    read_only=True,
)
MODEL_INERTIA = Param(
    "model.inertia_kg_m2",
    0.35,
    "Controller's engine+dyno inertia J_e [kg m^2]",
    low=0.01,
    high=20.0,
    open_low=True,
)
MODEL_LOAD = Param(
    "model.load_torque_nm",
    67.7,
    "Controller's load torque T_L [N m] (paper: 67.7)",
    low=-500.0,
    high=1000.0,
)
MODEL_CT = Param(
    "model.ct",
    1.0,
    "Controller's nominal torque constant C_t [1]",
    low=0.05,
    high=10.0,
    read_only=True,
)
MODEL_MAX = Param(
    "model.max_kg_s",
    0.18,
    "Controller's nominal throttle MAX [kg/s]",
    low=0.001,
    high=2.0,
    read_only=True,
)
CT_MIN = Param(
    "ct.min_ratio",
    0.3,
    "Lower bound of Ct_hat, fraction of model.ct (projection; "
    "an estimate below it is refused on receipt)",
    low=0.01,
    high=1.0,
    read_only=True,
)
CT_MAX = Param(
    "ct.max_ratio",
    2.0,
    "Upper bound of Ct_hat, fraction of model.ct",
    low=1.0,
    high=10.0,
    read_only=True,
)
MAX_MIN = Param(
    "max.min_ratio",
    0.3,
    "Lower bound of MAX_hat, fraction of model.max_kg_s",
    low=0.01,
    high=1.0,
    read_only=True,
)
MAX_MAX = Param(
    "max.max_ratio",
    2.0,
    "Upper bound of MAX_hat, fraction of model.max_kg_s",
    low=1.0,
    high=10.0,
    read_only=True,
)
WATCHDOG = Param(
    "watchdog.timeout_periods",
    3.0,
    "An input whose newest sample is older than this many periods is stale. Sized "
    "from the measured jitter (README, Timing); 3.0 puts the safe command within "
    "3 periods of a fault",
    low=1.5,
    high=100.0,
    read_only=True,
)
RECOVER = Param(
    "watchdog.recover_within_s",
    0.25,
    "A stale input is first a hold: the actuator commands the safe angle at once and "
    "resumes, bumpless from the safe angle it commanded (or the measured plate if more "
    "closed), on the next valid sample if that comes within this time; a longer silence "
    "latches a trip. 0: every stale input trips",
    low=0.0,
    high=5.0,
    read_only=True,
)
FUTURE = Param(
    "stamps.future_tolerance_periods",
    1.0,
    "A message stamped more than this many periods ahead of the receiver's clock is refused",
    low=0.0,
    high=100.0,
    read_only=True,
)
STEP_DEG = Param(
    "stepper.step_deg",
    0.9,
    "Stepper step [deg] (paper: 0.9)",
    low=0.0001,
    high=10.0,
    open_low=True,
    read_only=True,
)
RATE_DEG = Param(
    "stepper.max_rate_deg_s",
    900.0,
    "Stepper rate [deg/s] (paper: 900)",
    low=1.0,
    high=10000.0,
    read_only=True,
)
MIN_DEG = Param(
    "stepper.min_deg", 0.926, "Closed plate stop [deg]", low=0.0, high=90.0, read_only=True
)
MAX_DEG = Param(
    "stepper.max_deg", 79.56, "Open plate stop [deg]", low=0.0, high=90.0, read_only=True
)
SAFE_DEG = Param(
    "safe_angle_deg",
    0.926,
    "Safe plate position on a fault [deg]",
    low=0.0,
    high=90.0,
    read_only=True,
)
RT_PRIORITY = Param(
    "realtime.priority",
    0,
    "SCHED_FIFO priority of the node's process "
    "(1-98); 0 leaves the default scheduler (the realtime option is off)",
    low=0,
    high=98,
    read_only=True,
)
RT_CPUS = Param(
    "realtime.cpus",
    "",
    "CPUs to pin the process to, comma-separated (e.g. '1'), with a realtime.priority or "
    "without one; empty: no pinning",
    read_only=True,
)
RT_LOCK = Param(
    "realtime.lock_memory",
    True,
    "With a priority set: lock the process's memory "
    "(mlockall) and prefault a heap reserve that is kept (no trim, no mmap), "
    "so no page fault stalls the sample path",
    read_only=True,
)
RT_SHM = Param(
    "dds.shared_memory",
    "off",
    "Fast DDS's shared-memory transport for the node's process: off (UDPv4 only, the default), "
    "on, or auto: off with a realtime.priority set, on otherwise. Beside busy processes a "
    "process joining over shared memory can stall the graph about 330 ms (README, Timing). An "
    "environment that already chooses Fast DDS's transports is left as it is",
    choices=("auto", "on", "off"),
    read_only=True,
)

RT_BACKGROUND = Param(
    "realtime.background",
    False,
    "Run the node's process under SCHED_BATCH at nice 10 (no privilege needed), for a process "
    "off the sample's path: its wake-ups then do not preempt the plant or the control chain. "
    "config/modes/background.yaml sets it for the recorder and the lifecycle manager; a "
    "process hosting a node without it, or with a realtime.priority, is left on its scheduler "
    "(README, Timing)",
    read_only=True,
)

STEPPER = (STEP_DEG, RATE_DEG, MIN_DEG, MAX_DEG, SAFE_DEG)
#: an actuator node's own (the driver judges commands by the shared stepper.max_rate_deg_s)
STEP_LOSS = (
    Param(
        "step_loss.tolerance_deg",
        0.0,
        "Robust addition: once the step count has held for two samples, a gap to the throttle "
        "position sensor's plate that moved by this much [deg] means lost steps, and the "
        "controller's moves come down one step a sample (it never moves the plate: a wrong "
        "reading can only slow them; the way to the safe angle keeps the full rate). 0: off, "
        "the paper's open-loop stepper",
        low=0.0,
        high=10.0,
        read_only=True,
    ),
    Param(
        "step_loss.min_rate_deg_s",
        450.0,
        "The slowest the step-loss monitor takes the controller's moves [deg/s]",
        low=1.0,
        high=10000.0,
        read_only=True,
    ),
)
REALTIME = (RT_PRIORITY, RT_CPUS, RT_LOCK, RT_SHM, RT_BACKGROUND)
INTRA_PROCESS = Param(
    "use_intra_process_comms",
    True,
    "In a container (throttle_container): take the topics another of its nodes publishes "
    "straight from that node, not through DDS (rclcpp's option of that name; a node of the "
    "sample's path only). DDS still carries every topic to the other processes",
    read_only=True,
)
TIMING = (SAMPLE_PERIOD, WATCHDOG, RECOVER, FUTURE) + REALTIME + (INTRA_PROCESS,)


def _stepper_rules():
    return (
        lambda v: (
            None
            if v["stepper.min_deg"] < v["stepper.max_deg"]
            else "stepper.min_deg must be below stepper.max_deg"
        ),
        lambda v: (
            None
            if v["stepper.min_deg"] <= v["safe_angle_deg"] <= v["stepper.max_deg"]
            else "safe_angle_deg must lie between the plate stops"
        ),
    )


ENGINE_PLANT = Schema(
    "engine_plant",
    (
        *TIMING,
        MAPS_FILE,
        *STEPPER,
        Param(
            "engine",
            "maps",
            "Engine model: maps (the controller's own model, as the paper's "
            "simulations) or teststand (an engine built from physics that the controller does "
            "not know, as the paper's experiment)",
            choices=("maps", "teststand"),
            read_only=True,
        ),
        Param(
            "substeps",
            6,
            "RK4 integration steps per sample period",
            low=1,
            high=100,
            read_only=True,
        ),
        Param("duration_s", 10.0, "Run length [s]; 0 runs until stopped", low=0.0, high=1e6),
        Param(
            "lockstep_timeout_s",
            2.0,
            "Lock-step: wall time to wait for the throttle command "
            "before the plant applies the closed plate for that sample [s]",
            low=0.01,
            high=60.0,
        ),
        Param(
            "start_nodes",
            "",
            "Comma-separated nodes that must report ready (on /diagnostics) "
            "before the first sample; empty: start at once",
            read_only=True,
        ),
        Param("seed", 1, "Seed of the sensor noise", low=0, high=2**31 - 1, read_only=True),
        Param(
            "initial_speed_rpm",
            3000.0,
            "Initial engine speed, in equilibrium [rpm]",
            low=300.0,
            high=6500.0,
            read_only=True,
        ),
        Param(
            "plant.ct",
            1.0,
            "True torque constant C_t [1] (maps engine; scales the test stand's torque too)",
            low=0.05,
            high=10.0,
        ),
        Param(
            "plant.max_kg_s",
            0.18,
            "True throttle MAX [kg/s] (maps engine; scales the test stand's throttle flow too)",
            low=0.001,
            high=2.0,
        ),
        Param(
            "plant.inertia_kg_m2", 0.35, "True engine+dyno inertia [kg m^2]", low=0.01, high=20.0
        ),
        Param(
            "plant.temperature_k",
            300.0,
            "Manifold air temperature [K] (maps engine)",
            low=200.0,
            high=400.0,
        ),
        Param(
            "plant.fuel_delay_s",
            0.01,
            "Fuelling part of the throttle-to-torque delay [s]",
            low=0.0,
            high=0.2,
        ),
        Param(
            "plant.delay_cycles",
            1.0,
            "Transport delay in engine cycles (4*pi/w each)",
            low=0.0,
            high=5.0,
        ),
        Param(
            "plant.plate_rate_deg_s",
            900.0,
            "Plate slew rate [deg/s] (paper: 900)",
            low=1.0,
            high=10000.0,
        ),
        Param(
            "load.torque_nm", 67.7, "Dynamometer load [N m] (paper: 67.7)", low=-500.0, high=1000.0
        ),
        Param("load.step_times_s", [], "Times of load steps [s]"),
        Param("load.step_torques_nm", [], "Size of each load step [N m]"),
        Param(
            "load.speed_coefficient_nm_s_rad",
            0.0,
            "Speed-dependent load slope [N m per rad/s]",
            low=-10.0,
            high=10.0,
        ),
        Param(
            "load.speed_ref_rpm",
            3000.0,
            "Speed at which the speed-dependent part is zero [rpm]",
            low=0.0,
            high=10000.0,
        ),
        Param(
            "load.fade_speed_rpm",
            300.0,
            "Below this speed the absorber's torque fades "
            "linearly to zero at standstill [rpm]: a stalled engine is not loaded",
            low=0.0,
            high=3000.0,
        ),
        Param(
            "noise.speed_rpm",
            7.0,
            "Speed sensor noise, 1 sigma [rpm] (paper's 20 rpm as 3 sigma)",
            low=0.0,
            high=200.0,
        ),
        Param(
            "noise.pressure_pa",
            100.0,
            "Manifold pressure sensor noise, 1 sigma [Pa]",
            low=0.0,
            high=10000.0,
        ),
        Param(
            "noise.temperature_k",
            0.0,
            "Manifold temperature sensor noise, 1 sigma [K]",
            low=0.0,
            high=20.0,
        ),
        Param(
            "noise.flow_kg_s",
            0.0005,
            "Throttle-body air flow sensor noise, 1 sigma [kg/s]",
            low=0.0,
            high=0.1,
        ),
        Param(
            "fault.kind", "none", "Sensor fault to inject (the fault campaign)", choices=FAULT_KINDS
        ),
        Param(
            "fault.start_s",
            1.0,
            "When the injected fault starts [s of run time]",
            low=0.0,
            high=1e6,
        ),
        Param("fault.duration_s", 0.5, "How long it lasts [s]", low=0.0, high=1e6),
        Param(
            "teststand.model_error_seed",
            0,
            "Test stand: seed of the calibration scatter of its "
            "volumetric efficiency and friction (0: the nominal test-stand engine)",
            low=0,
            high=2**31 - 1,
            read_only=True,
        ),
        Param(
            "teststand.speed_noise_rpm",
            20.0,
            "Test stand: speed sensor jitter, peak [rpm] (the "
            "paper's 20 rpm noise level of its speed sensor)",
            low=0.0,
            high=200.0,
        ),
        Param(
            "teststand.step_loss_rate_deg_s",
            720.0,
            "Test stand: the stepper loses steps when asked to slew faster than this [deg/s]",
            low=1.0,
            high=10000.0,
        ),
        Param(
            "teststand.pressure_ripple_pct",
            2.0,
            "Test stand: the firing pulsation on the manifold pressure reading, amplitude at "
            "three times the crank frequency [% of the pressure]",
            low=0.0,
            high=20.0,
        ),
    ),
    rules=(
        lambda v: (
            None
            if len(v["load.step_times_s"]) == len(v["load.step_torques_nm"])
            else "load.step_times_s and load.step_torques_nm need the same length"
        ),
        *_stepper_rules(),
    ),
)

SENSOR_FILTERS = Schema("sensor_filters", (*TIMING, MAPS_FILE, SPEED_TAU))

SPEED_REFERENCE = Schema(
    "speed_reference",
    (
        *TIMING,
        Param("profile", "sine", "Reference shape", choices=("sine", "step", "table", "constant")),
        Param("mean_rpm", 3000.0, "Sine mean / constant speed [rpm]", low=300.0, high=6500.0),
        Param("amplitude_rpm", 100.0, "Sine amplitude [rpm]", low=0.0, high=3000.0),
        Param("frequency_hz", 1.0, "Sine frequency [Hz]", low=0.0, high=20.0),
        Param("ramp_in_s", 0.5, "Sine amplitude ramp-in time [s]", low=0.0, high=60.0),
        Param("step.initial_rpm", 2850.0, "Step start speed [rpm]", low=300.0, high=6500.0),
        Param("step.final_rpm", 3150.0, "Step end speed [rpm]", low=300.0, high=6500.0),
        Param("step.time_s", 1.0, "Step time [s]", low=0.0, high=1e6),
        Param(
            "step.duration_s",
            0.3,
            "Step blend duration (minimum jerk) [s]; 0: a sharp step",
            low=0.0,
            high=60.0,
        ),
        Param("table.times_s", [0.0], "Table reference times [s], increasing"),
        Param("table.speeds_rpm", [3000.0], "Table reference speeds [rpm]"),
        Param(
            "preview_horizon_s",
            0.24,
            "How far ahead the published preview reaches [s]; it must "
            "cover the speed surface's time advance at its lowest reference speed",
            low=0.0,
            high=2.0,
        ),
    ),
    rules=(
        lambda v: (
            None
            if len(v["table.times_s"]) == len(v["table.speeds_rpm"])
            else "table.times_s and table.speeds_rpm need the same length"
        ),
    ),
)

SPEED_SURFACE = Schema(
    "speed_surface",
    (
        *TIMING,
        MAPS_FILE,
        SPEED_TAU,
        MODEL_INERTIA,
        MODEL_LOAD,
        MODEL_CT,
        CT_MIN,
        CT_MAX,
        Param(
            "lambda1",
            10.0,
            "Speed surface gain lambda1 [1/s] (paper: 10)",
            low=0.0,
            high=200.0,
            open_low=True,
        ),
        Param("filter_reference", True, "Filter the reference like the speed before forming S1"),
        Param(
            "time_advance.mode",
            "preview",
            "Advance of wdot_des: none, extrapolate (eq 22), preview",
            choices=("none", "extrapolate", "preview"),
        ),
        Param(
            "time_advance.fuel_delay_s",
            0.01,
            "Advance model: fuelling delay [s]",
            low=0.0,
            high=0.2,
        ),
        Param("time_advance.delay_cycles", 1.0, "Advance model: engine cycles", low=0.0, high=5.0),
        Param(
            "time_advance.extra_s",
            0.018,
            "Advance model: extra lag of filters and manifold [s] (0.018 measured best, README)",
            low=-0.1,
            high=0.2,
        ),
        Param(
            "robust.switching_gain_rpm_s",
            0.0,
            "Switching term k of -J_e*k*sat(S1/phi) [rpm/s]; 0: off (the paper's law)",
            low=0.0,
            high=1e5,
        ),
        Param(
            "robust.boundary_layer_rpm",
            20.0,
            "Boundary layer phi of the switching term [rpm]",
            low=0.1,
            high=1000.0,
        ),
        Param(
            "robust.integral_gain_1_s2",
            0.0,
            "Integral action k_i of -J_e*k_i*int(S1) [1/s^2]; 0: off (the paper's law)",
            low=0.0,
            high=1e4,
        ),
        Param(
            "robust.inertia_gain",
            0.0,
            "Inertia estimate: gamma_J of the instrumental-variable gradient on the equation "
            "error J_hat*dw/dt - (T(t - t_adv) - T_L) [kg m^2/s]; 0: off (J_e fixed, the paper)",
            low=0.0,
            high=1.0,
        ),
        Param(
            "robust.advance_gain",
            0.0,
            "Advance estimate: gamma_t of the normalised gradient on the inertia estimate's "
            "equation error, its instrument the reference's jerk [1/s]; 0: off (the modelled "
            "advance)",
            low=0.0,
            high=10.0,
        ),
        Param(
            "robust.ident_lag_s",
            0.0,
            "Inertia and advance estimates: the torque demand is read t_adv + this far back "
            "(the part of the delay from demand to acceleration that the best-tracking advance "
            "leaves out) [s]",
            low=-0.03,
            high=0.03,
        ),
        Param(
            "robust.air_path_lead_s",
            0.0,
            "Direction-dependent advance L: the air mass is asked for the larger of the desired "
            "torques at t_adv + L/2 and t_adv - L/2 (a falling charge reaches the torque about "
            "this much sooner than a rising one) [s]; 0: off (one advance, the paper)",
            low=0.0,
            high=0.1,
        ),
        Param(
            "reference.min_speed_rpm",
            600.0,
            "Lowest reference speed followed [rpm]",
            low=0.0,
            high=6500.0,
            read_only=True,
        ),
        Param(
            "reference.max_speed_rpm",
            6000.0,
            "Highest reference speed followed [rpm]",
            low=100.0,
            high=6500.0,
            read_only=True,
        ),
        Param(
            "reference.max_accel_rpm_s",
            4000.0,
            "Largest reference acceleration followed [rpm/s]",
            low=1.0,
            high=1e5,
            read_only=True,
        ),
        Param(
            "reference.max_jerk_rpm_s2",
            1e5,
            "Largest reference jerk followed [rpm/s^2]",
            low=1.0,
            high=1e9,
            read_only=True,
        ),
    ),
    rules=(
        lambda v: (
            None
            if v["reference.min_speed_rpm"] < v["reference.max_speed_rpm"]
            else "reference.min_speed_rpm must be below reference.max_speed_rpm"
        ),
    ),
)

MANIFOLD_SURFACE = Schema(
    "manifold_surface",
    (
        *TIMING,
        MAPS_FILE,
        MODEL_MAX,
        MAX_MIN,
        MAX_MAX,
        *STEPPER,
        *STEP_LOSS,
        Param(
            "lambda2",
            80.0,
            "Manifold surface gain lambda2 [1/s] (paper: 80)",
            low=0.0,
            high=1000.0,
            open_low=True,
        ),
        Param(
            "mass_filter_time_constant_s",
            0.02,
            "Filter on m_a_des [s] (paper: 0.02)",
            low=0.0,
            high=0.5,
            read_only=True,
        ),
        Param(
            "form",
            "modified",
            "Surface form: modified (eq 17) or plain (eq 13)",
            choices=("modified", "plain"),
        ),
        Param("pri_floor", 0.05, "Floor on PRI in the TC inversion", low=0.001, high=1.0),
    ),
    rules=_stepper_rules(),
)

ADAPTATION = Schema(
    "adaptation",
    (
        *TIMING,
        MODEL_INERTIA,
        MODEL_LOAD,
        MODEL_CT,
        MODEL_MAX,
        CT_MIN,
        CT_MAX,
        MAX_MIN,
        MAX_MAX,
        Param(
            "ct.law",
            "off",
            "C_t adaptation: off, original (eq 32), modified (eq 39)",
            choices=("off", "original", "modified"),
        ),
        Param("ct.gain", 5e-4, "a1 of eqs (32)/(39) [s^2/rad^2]", low=0.0, high=1.0),
        Param(
            "ct.scale_invariant",
            False,
            "Robust addition: C_t rate times (Ct_hat/C_t nominal)^2, so the adaptation loop is "
            "as fast with C_t 50 % low as on the nominal engine; false: the paper's law",
        ),
        Param(
            "max.law",
            "off",
            "MAX adaptation: off, original (eq 38), modified (eq 41)",
            choices=("off", "original", "modified"),
        ),
        Param("max.gain", 2500.0, "a2 of eqs (38)/(41) [1/(kg s)]", low=0.0, high=1e7),
        Param(
            "max.average_time_constant_s",
            1.0,
            "Averaging of mdot_ai_des for eq (41) [s]",
            low=0.01,
            high=100.0,
        ),
    ),
)

PI_CONTROLLER = Schema(
    "pi_controller",
    (
        *TIMING,
        MAPS_FILE,
        SPEED_TAU,
        MODEL_LOAD,
        MODEL_MAX,
        MODEL_INERTIA,
        *STEPPER,
        *STEP_LOSS,
        Param(
            "kp_deg_per_rpm",
            0.0126,
            "Proportional gain [deg of plate per rpm of error]",
            low=0.0,
            high=10.0,
        ),
        Param("ki_deg_per_rpm_s", 0.01, "Integral gain [deg per rpm s]", low=0.0, high=100.0),
        Param(
            "feedforward",
            False,
            "Add the static-map plate angle of T_L + J_e*wdot_des at w_des, "
            "advanced by the time advance below",
        ),
        Param(
            "time_advance_s",
            0.0,
            "Feedforward read from the reference this far ahead [s] (the "
            "delay it compensates; 0: none)",
            low=0.0,
            high=0.5,
        ),
        Param(
            "temperature_k",
            300.0,
            "Nominal manifold temperature for the feedforward [K]",
            low=200.0,
            high=400.0,
        ),
    ),
    rules=_stepper_rules(),
)

RECORDER = Schema(
    "recorder",
    (
        *REALTIME,
        Param(
            "bag_path",
            "",
            "Folder of the bag to write (must not exist); relative paths are "
            "under $THROTTLE_BAG_DIR or, without it, $ROS_HOME/throttle_bags "
            "(~/.ros/throttle_bags);"
            " empty: throttle_<date>_<time> there",
            read_only=True,
        ),
        Param(
            "storage",
            "mcap",
            "Storage plugin (split files need mcap)",
            choices=("mcap", "sqlite3"),
            read_only=True,
        ),
        Param(
            "topics",
            "",
            "Comma-separated topics to record; empty: every topic of the graph",
            read_only=True,
        ),
        Param(
            "exclude_topics",
            "/rosout,/parameter_events",
            "Comma-separated topics never recorded",
            read_only=True,
        ),
        Param(
            "discovery_period_s",
            0.2,
            "How often new topics are looked for [s]",
            low=0.01,
            high=60.0,
            read_only=True,
        ),
        Param(
            "max_message_bytes",
            65536,
            "A message longer than this is not recorded (counted on /diagnostics): a flood of "
            "oversized messages cannot fill the disk",
            low=1024,
            high=2**31 - 1,
            read_only=True,
        ),
        Param(
            "split_duration_s",
            10.0,
            "Start a new file of the bag every this many seconds of "
            "receive time (as rosbag2's --max-bag-duration); 0: one file",
            low=0.0,
            high=1e6,
            read_only=True,
        ),
    ),
)

LIFECYCLE_MANAGER = Schema(
    "lifecycle_manager",
    (
        *REALTIME,
        Param(
            "node_names",
            "",
            "Comma-separated managed nodes, brought up in this order",
            read_only=True,
        ),
        Param("autostart", True, "Configure and activate the nodes at start", read_only=True),
        Param(
            "transition_timeout_s",
            20.0,
            "How long to wait for each node's lifecycle services and transitions [s]",
            low=0.1,
            high=600.0,
            read_only=True,
        ),
    ),
)

#: Sections of a scenario file that no node reads: the runner and the analysis do.
ANALYSIS = Schema(
    "analysis",
    (
        Param("title", "", "Scenario title"),
        Param("figure", "", "The paper's figure(s) this scenario reproduces"),
        Param(
            "settle_time_s",
            1.0,
            "Metrics ignore the first settle_time_s of the run [s]",
            low=0.0,
            high=1e6,
        ),
        Param(
            "controller",
            "sliding",
            "Controller of the run: the sliding surfaces or the PI baseline",
            choices=("sliding", "pi"),
        ),
        Param(
            "base",
            "",
            "A file of scenarios/base/ the scenario builds on (its parameters come between "
            "defaults.yaml and the scenario's own); empty: none",
            read_only=True,
        ),
    ),
)
