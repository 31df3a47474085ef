"""ROS-free core of the pneumatic teleoperation system.

Plant (Eq. 1-2), servovalve characteristic and its Eq. (4) polynomial fit,
tangent linearization (Eq. 5-8), 4-channel controller (Eq. 11-13), hand and
environment models, delay line, in-process simulator and metrics.  Nothing in
this package imports a middleware.
"""
from __future__ import annotations

__version__ = "0.1.0"
