"""swift_fdi."""

__version__ = '0.1.0'
