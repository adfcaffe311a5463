"""vsensor: virtual sensors identified directly from data, shipped as FMI 2.0 FMUs."""

__version__ = "0.1.0"
