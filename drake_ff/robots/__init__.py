"""Robots: the motor data loader and, per robot, its model, data and defaults."""
