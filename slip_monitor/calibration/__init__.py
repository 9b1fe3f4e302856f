"""Calibration measurement files and the parameter file they update (the fits are model.calibration)."""
