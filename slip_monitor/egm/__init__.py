"""ABB IRC5 Externally Guided Motion (EGM), free of ROS.

One job per module:

* :mod:`~slip_monitor.egm.proto`: the ``egm.proto`` schema as protobuf classes (no ``protoc``);
* :mod:`~slip_monitor.egm.wire`: ``EgmRobot`` datagrams decoded into records and encoded;
* :mod:`~slip_monitor.egm.clocks`: the controller clock onto ROS time, and header.seqno gaps;
* :mod:`~slip_monitor.egm.kernel`: the kernel's count of datagrams lost to a full receive buffer;
* :mod:`~slip_monitor.egm.stream`: :class:`~slip_monitor.egm.stream.EgmInput`, every datagram
  a bridge receives checked, stamped and counted.

:mod:`slip_monitor.nodes.egm_bridge` does the socket and the publishing,
:mod:`slip_monitor.commands.egm_simulator` the sending side. Units at this
edge: the controller sends joints in degrees; every record returned holds
radians. Times are integer nanoseconds. The bridge is passive: it only
reads ``EgmRobot``; ``EgmSensor`` is built so that tests and tools can
encode it, never to command a robot.
"""
