# Every parameter of the monitor nodes in fdi.launch.xml, at its default (the node modules'
# PARAMS tables are the one home of these; tests/nodes/test_parameters.py holds this file to
# them). Copy it, change what you need, and pass it as params_file:=my.yaml. The launch file
# sets surface, model_dir and use_sim_time itself, after this file.

/**/imu_filter:
  ros__parameters:
    # causal moving-mean window, samples (what the models were trained on) [>= 1, <= 10000]
    window: 25
    # a gap longer than this (s), or time going back, restarts the mean [> 0]
    reset_after_s: 0.5

/**/elevator_detector:
  ros__parameters:
    # the surface this detector watches [one of elevator, aileron]
    surface: elevator
    # folder of the models and manifest.json; empty = the shipped models
    model_dir: ''
    # the model's name in the manifest; empty = the surface
    model: ''
    # the status name; empty = swift_fdi: <surface> actuator
    monitor_name: ''
    # the status's hardware_id; empty = swift/<surface>
    hardware_id: ''
    # P(fault) above which a sample counts towards an alarm [> 0, <= 1]  (changeable at run time)
    threshold: 0.7
    # consecutive samples above (below) the threshold that raise (clear) the alarm [>= 1, <= 100000]  (changeable at run time)
    persistence: 25
    # seconds without a sample before the status says STALE [> 0]  (changeable at run time)
    stale_after: 1.0
    # seconds between periodic statuses (a level change is published at once) [> 0]  (changeable at run time)
    status_period_s: 1.0
    # a status for every sample, stamped with its time (benchmarks, debugging; not for flight: /diagnostics traffic at the IMU rate)  (changeable at run time)
    status_every_sample: false

/**/aileron_detector:
  ros__parameters:
    # the surface this detector watches [one of elevator, aileron]
    surface: aileron
    # folder of the models and manifest.json; empty = the shipped models
    model_dir: ''
    # the model's name in the manifest; empty = the surface
    model: ''
    # the status name; empty = swift_fdi: <surface> actuator
    monitor_name: ''
    # the status's hardware_id; empty = swift/<surface>
    hardware_id: ''
    # P(fault) above which a sample counts towards an alarm [> 0, <= 1]  (changeable at run time)
    threshold: 0.7
    # consecutive samples above (below) the threshold that raise (clear) the alarm [>= 1, <= 100000]  (changeable at run time)
    persistence: 25
    # seconds without a sample before the status says STALE [> 0]  (changeable at run time)
    stale_after: 1.0
    # seconds between periodic statuses (a level change is published at once) [> 0]  (changeable at run time)
    status_period_s: 1.0
    # a status for every sample, stamped with its time (benchmarks, debugging; not for flight: /diagnostics traffic at the IMU rate)  (changeable at run time)
    status_every_sample: false

/**/control_response:
  ros__parameters:
    # folder of control_response.json; empty = the shipped models
    model_dir: ''
    # seconds without a sample before the status says STALE [> 0]  (changeable at run time)
    stale_after: 1.0
    # seconds between periodic statuses (a level change is published at once) [> 0]  (changeable at run time)
    status_period_s: 1.0

/**/fault_isolator:
  ros__parameters:
    # folder of the models and manifest.json; empty = the shipped models
    model_dir: ''
    # the isolator model's name in the manifest
    model: isolator
    # seconds between periodic statuses (a level change is published at once) [> 0]  (changeable at run time)
    status_period_s: 1.0
