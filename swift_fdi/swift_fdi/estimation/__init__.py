"""Onboard estimation with the aircraft model: the model filter and the bank of fault
hypotheses (the effectiveness estimator). Unlike core/, this needs the simulator's model
(swift_sim) and its numba kernels: the onboard computer knows its aircraft."""
