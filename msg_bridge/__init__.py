"""Conversions between ROS messages and arrays, and the IRC5 EGM bridge.

Nothing else in the package builds or reads ROS messages.
"""
