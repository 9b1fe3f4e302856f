"""Offline reports: one log through the model, its text and JSON, every experiment against the thesis, every figure."""
