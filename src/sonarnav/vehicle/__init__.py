"""The vehicle: quadrotor kinematics at constant altitude and the altitude hold."""
