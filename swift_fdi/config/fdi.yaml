# Every parameter of the monitor nodes in fdi.launch.xml, at its default (the node modules'
# PARAMS tables are the one home of these; tests/nodes/test_parameters.py holds this file to
# them). Copy it, change what you need, and pass it as params_file:=my.yaml. The launch file
# sets surface, model_dir and use_sim_time itself, after this file.

/**/imu_filter:
  ros__parameters:
    # causal moving-mean window, samples (what the models were trained on) [>= 1, <= 10000] (start-up)
    window: 25
    # the IMU rate the models were trained for (Hz): the mean is over the samples of the last window periods of it, however many of them arrived [> 0] (start-up)
    sample_rate_hz: 50.0
    # a gap longer than this (s), or time going back, restarts the mean [> 0] (start-up)
    reset_after_s: 0.5
    # wall seconds without an input sample before the status says STALE (a dead IMU, a dead simulator: a steady clock, since sim time stops with the simulator) [> 0] (run time)
    stale_after: 1.0

/**/elevator_detector:
  ros__parameters:
    # the surface this detector watches [one of elevator, aileron] (next configure)
    surface: elevator
    # folder of the models and manifest.json; empty = the shipped models (next configure)
    model_dir: ''
    # what the SVM classifies: imu (the filtered IMU, the paper's models) or innovation (the effectiveness estimator's normalised innovations, the residual models: the estimator must run); with model_dir empty, the shipped models of that kind [one of imu, innovation] (next configure)
    features: imu
    # the model's name in the manifest; empty = the surface (next configure)
    model: ''
    # the status's task (its name after '<node>: '); empty = <surface> actuator (next configure)
    monitor_name: ''
    # the status's hardware_id; empty = <vehicle>/<surface> (next configure)
    hardware_id: ''
    # turbulence level the flight expects (the effectiveness estimator's): which of the model's alarm rules runs (residual models carry one per level) [one of none, light, moderate] (next configure)
    turbulence: light
    # P(fault) above which a sample counts towards an alarm; 0 = the model's own (its manifest's alarm rule, set from the false-alarm budget; 0.7 without one) [>= 0, <= 1] (run time)
    threshold: 0.0
    # samples above (below) the threshold for this many periods of the model rate raise (clear) the alarm; 0 = the model's own (25 without one) [>= 0, <= 100000] (run time)
    persistence: 0
    # seconds without a sample before the status says STALE [> 0] (run time)
    stale_after: 1.0
    # seconds without an actuator command, once commands were heard, before the detector says WARN no actuator commands and withholds its verdict (its model is of the closed loop: a dead controller is not an actuator fault); 0 = never [>= 0] (run time)
    commands_timeout: 0.5
    # hold a confirmed fault in ERROR until ~/reset (false: it clears when the evidence does) (next configure)
    latch: true
    # seconds between periodic statuses (a level change is published at once) [> 0] (run time)
    status_period_s: 0.5
    # configure and activate at start (false: wait for a lifecycle manager) (start-up)
    autostart: true
    # a status for every sample, stamped with its time (benchmarks, debugging; not for flight: /diagnostics traffic at the IMU rate) (run time)
    status_every_sample: false

/**/aileron_detector:
  ros__parameters:
    # the surface this detector watches [one of elevator, aileron] (next configure)
    surface: aileron
    # folder of the models and manifest.json; empty = the shipped models (next configure)
    model_dir: ''
    # what the SVM classifies: imu (the filtered IMU, the paper's models) or innovation (the effectiveness estimator's normalised innovations, the residual models: the estimator must run); with model_dir empty, the shipped models of that kind [one of imu, innovation] (next configure)
    features: imu
    # the model's name in the manifest; empty = the surface (next configure)
    model: ''
    # the status's task (its name after '<node>: '); empty = <surface> actuator (next configure)
    monitor_name: ''
    # the status's hardware_id; empty = <vehicle>/<surface> (next configure)
    hardware_id: ''
    # turbulence level the flight expects (the effectiveness estimator's): which of the model's alarm rules runs (residual models carry one per level) [one of none, light, moderate] (next configure)
    turbulence: light
    # P(fault) above which a sample counts towards an alarm; 0 = the model's own (its manifest's alarm rule, set from the false-alarm budget; 0.7 without one) [>= 0, <= 1] (run time)
    threshold: 0.0
    # samples above (below) the threshold for this many periods of the model rate raise (clear) the alarm; 0 = the model's own (25 without one) [>= 0, <= 100000] (run time)
    persistence: 0
    # seconds without a sample before the status says STALE [> 0] (run time)
    stale_after: 1.0
    # seconds without an actuator command, once commands were heard, before the detector says WARN no actuator commands and withholds its verdict (its model is of the closed loop: a dead controller is not an actuator fault); 0 = never [>= 0] (run time)
    commands_timeout: 0.5
    # hold a confirmed fault in ERROR until ~/reset (false: it clears when the evidence does) (next configure)
    latch: true
    # seconds between periodic statuses (a level change is published at once) [> 0] (run time)
    status_period_s: 0.5
    # configure and activate at start (false: wait for a lifecycle manager) (start-up)
    autostart: true
    # a status for every sample, stamped with its time (benchmarks, debugging; not for flight: /diagnostics traffic at the IMU rate) (run time)
    status_every_sample: false

/**/control_response:
  ros__parameters:
    # folder of control_response.json; empty = the shipped models (next configure)
    model_dir: ''
    # turbulence level the flight expects (the effectiveness estimator's): which of the file's thresholds run (they are set per level from the false-alarm budget) [one of none, light, moderate] (next configure)
    turbulence: light
    # seconds without a sample before the status says STALE [> 0] (run time)
    stale_after: 1.0
    # hold a confirmed fault in ERROR until ~/reset (false: it clears when the evidence does) (next configure)
    latch: true
    # seconds between periodic statuses (a level change is published at once) [> 0] (run time)
    status_period_s: 0.5
    # configure and activate at start (false: wait for a lifecycle manager) (start-up)
    autostart: true

/**/fault_isolator:
  ros__parameters:
    # folder of the models and manifest.json; empty = the shipped models (next configure)
    model_dir: ''
    # what the SVM classifies: imu (the filtered IMU, the paper's models) or innovation (the effectiveness estimator's normalised innovations, the residual models: the estimator must run); with model_dir empty, the shipped models of that kind [one of imu, innovation] (next configure)
    features: imu
    # the isolator model's name in the manifest (next configure)
    model: isolator
    # wall seconds without a status from a reporter in ERROR before its alarm lapses (a dead detector: the isolator then says STALE; reporters publish twice a second) [> 0] (run time)
    reporter_timeout: 1.5
    # hold a confirmed fault in ERROR until ~/reset (false: it clears when the evidence does) (next configure)
    latch: true
    # seconds between periodic statuses (a level change is published at once) [> 0] (run time)
    status_period_s: 0.5
    # configure and activate at start (false: wait for a lifecycle manager) (start-up)
    autostart: true

/**/effectiveness_estimator:
  ros__parameters:
    # trim airspeed the model is linearised about for its covariance (m/s) [>= 12, <= 25] (next configure)
    airspeed_mps: 15.0
    # turbulence level the model expects (Dryden, MIL-F-8785C) [one of none, light, moderate] (next configure)
    turbulence: light
    # white-noise standard deviation of each accelerometer axis (m/s^2) [> 0] (next configure)
    accel_noise_std_mps2: 0.1
    # white-noise standard deviation of each gyro axis (rad/s) [> 0] (next configure)
    gyro_noise_std_radps: 0.01
    # IMU rate the model steps at (Hz) [>= 10, <= 1000] (next configure)
    sample_rate_hz: 50.0
    # surfaces tested, comma-separated (elevator, aileron, rudder) (next configure)
    surfaces: 'elevator,aileron'
    # false alarms per flight-hour the threshold is set from (Lorden + union bound) [> 0] (next configure)
    fa_budget_per_hour: 0.1
    # seconds without a sample before the status says STALE [> 0] (run time)
    stale_after: 1.0
    # hold a confirmed fault in ERROR until ~/reset (false: it clears when the evidence does) (next configure)
    latch: true
    # seconds between periodic statuses (a level change is published at once) [> 0] (run time)
    status_period_s: 0.5
    # configure and activate at start (false: wait for a lifecycle manager) (start-up)
    autostart: true

/**/diagnostic_aggregator:
  ros__parameters:
    # wall seconds without a status before it is published STALE (a dead node) [> 0] (run time)
    stale_after: 1.5
    # wall seconds between two publications of the tree [0.01 .. 60] (start-up)
    period: 0.25
