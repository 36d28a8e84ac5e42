"""swift_msgs_py."""

__version__ = '0.1.0'
