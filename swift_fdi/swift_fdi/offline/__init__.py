"""Offline tools: bag reading, the monitor graph over a recorded stream (replay), and the
batch kernels equal to the onboard rules."""
