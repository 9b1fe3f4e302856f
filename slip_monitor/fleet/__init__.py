"""Slip analysis over a fleet's logs: discovery, one log into table rows, part files, the Dask job, the report.

ROS-free, like the offline analysis it runs: every log goes through
:func:`slip_monitor.report.log_analysis.analyze_file`, the function
``slip-monitor analyze`` runs. doc/fleet.md is the user's manual.
"""
