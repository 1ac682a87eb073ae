"""Hydraulic actuation: cylinders, the bucket four-bar, pressures, pin loads, ISO 6015 tool forces."""
