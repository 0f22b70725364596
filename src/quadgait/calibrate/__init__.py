"""Odometry calibration from simulated trials (`quadgait calibrate`, paper §8)."""
