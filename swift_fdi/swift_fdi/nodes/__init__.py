"""The rclpy nodes: one thin adapter per executable, translating messages to and from the
onboard core (:mod:`swift_fdi.core`)."""
