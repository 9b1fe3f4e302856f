"""The thesis's experiments: reconstructed logs, the reported observations, the SYNTHETIC up-down log."""
