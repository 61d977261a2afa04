"""Gaussian-process regressors for disturbance learning (paper Section V)."""
