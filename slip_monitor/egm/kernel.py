"""The kernel's count of datagrams a UDP socket lost to a full receive buffer (Linux: SO_RXQ_OVFL, /proc/net/udp)."""

import socket
import struct
from pathlib import Path

# Linux's SO_RXQ_OVFL (asm-generic/socket.h); Python's socket module does not always name it.
SO_RXQ_OVFL = getattr(socket, 'SO_RXQ_OVFL', 40)
# Its ancillary data is one native __u32.
RXQ_OVFL_FORMAT = '=I'
ANCILLARY_BYTES = socket.CMSG_SPACE(struct.calcsize(RXQ_OVFL_FORMAT))
# /proc/net/udp(6) columns (after splitting on blanks) of the socket's inode and its drop count.
PROC_INODE_COLUMN = 9
PROC_DROPS_COLUMN = 12


def receive_buffer_drops(ancdata):
    """Datagrams the socket lost so far to a full receive buffer, from recvmsg's ancillary data.

    ancdata: the list of (level, type, bytes) of ``socket.recvmsg`` on a
    socket with SO_RXQ_OVFL set; the kernel attaches its running count
    (sk_drops, since the socket was opened) to each datagram. Returns the
    count, or None when the datagram carries none.
    """
    size = struct.calcsize(RXQ_OVFL_FORMAT)
    for level, kind, data in ancdata:
        if level == socket.SOL_SOCKET and kind == SO_RXQ_OVFL and len(data) >= size:
            return struct.unpack(RXQ_OVFL_FORMAT, data[:size])[0]
    return None


def proc_udp_drops(inode, ipv6=False, proc_net='/proc/net'):
    """The ``drops`` column of /proc/net/udp (udp6) for the socket with this inode; None if not listed."""
    try:
        lines = Path(proc_net, 'udp6' if ipv6 else 'udp').read_text().splitlines()[1:]
    except OSError:
        return None
    for line in lines:
        columns = line.split()
        if len(columns) > PROC_DROPS_COLUMN and columns[PROC_INODE_COLUMN] == str(inode):
            return int(columns[PROC_DROPS_COLUMN])
    return None

