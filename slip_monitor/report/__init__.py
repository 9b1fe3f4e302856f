"""Offline reports of logs: analysis, comparison with observations, plots, animation."""
