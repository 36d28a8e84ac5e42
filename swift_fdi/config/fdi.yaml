# Parameters of the monitor nodes (fdi.launch.xml). Everything left out keeps the node's
# default: threshold, persistence and stale_after of swift_fdi/core/monitor.py, the moving-mean
# window the models were trained with (swift_fdi/core/stream_filter.py); every parameter is in
# docs/design.md. Uncomment to override.
/**:
  ros__parameters:
    status_period_s: 1.0
# /elevator_detector:
#   ros__parameters:
#     threshold: 0.7
#     persistence: 25
#     stale_after: 1.0
