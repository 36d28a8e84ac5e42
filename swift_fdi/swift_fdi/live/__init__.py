"""The running graph: launch it and talk to it as a user would (tests, the demo), and the
sample bags recorded from it."""
