"""Learning: datasets, the SVM models, Bayesian tuning, training, model artifacts, the
control-response calibration, evaluation and metrics."""
