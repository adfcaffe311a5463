"""The two-step baseline: a vehicle model plus a Kalman filter, on the same measured signals as the
direct virtual sensors (importing this package registers its structure types)."""

from . import ride, yaw_filters  # noqa: F401  (registers kf_single_track, ekf_single_track, kf_ride)
