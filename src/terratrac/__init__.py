"""terratrac: predict and track the maximum traction of a wheeled robot on soft ground."""

__version__ = "0.1.0"
