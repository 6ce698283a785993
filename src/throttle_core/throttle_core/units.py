"""Unit conversions at the edges (scenario files, plots, logs); SI everywhere else."""

import math

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
RAD_PER_DEG = math.pi / 180.0
#: Specific gas constant of dry air [J/(kg K)].
R_AIR = 287.05
#: Standard atmosphere [Pa].
P_STANDARD = 101325.0


def rpm_to_rad_s(rpm):
    """Engine speed [rpm] -> [rad/s]."""
    return rpm / RPM_PER_RAD_S


def rad_s_to_rpm(rad_s):
    """Engine speed [rad/s] -> [rpm]."""
    return rad_s * RPM_PER_RAD_S


def deg_to_rad(deg):
    """Angle [deg] -> [rad]."""
    return deg * RAD_PER_DEG


def rad_to_deg(rad):
    """Angle [rad] -> [deg]."""
    return rad / RAD_PER_DEG
