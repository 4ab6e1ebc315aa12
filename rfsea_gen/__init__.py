"""rfsea-gen: verified external-force observers for series elastic actuators."""

__version__ = "0.1.0"
