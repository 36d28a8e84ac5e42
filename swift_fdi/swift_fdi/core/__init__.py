"""The onboard core: the monitors' decisions, posterior, stream filter and response models.

numpy and swift_msgs_py only (no rclpy, scikit-learn, numba or swift_sim): what a monitor
node runs per sample, and what the offline replay runs on the same samples.
"""
