"""rosbag2 bags of ``sensor_msgs/JointState`` <-> arrays, with ``rosbags`` (no rosbag2_py wheel).

Bags written here open in ``ros2 bag play`` / ``ros2 bag info``: a folder
with ``metadata.yaml`` and one ``.mcap`` (storage ``mcap``) or ``.db3``
(``sqlite3``) file. :func:`read_joint_bag` opens either the folder or the
storage file itself. Record times equal the header stamps on writing; on
reading, the header stamp is the sample time.

Metadata (a CSV log's ``# key: value`` lines) travels as rosbag2
``custom_data``: string pairs in the bag's ``metadata.yaml``, the same for
both storages (``ros2 bag info`` lists them; ``ros2 bag record
--custom-data key=value`` writes them too). A storage file read on its own
takes them from the ``metadata.yaml`` of the bag folder it sits in, if any.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from slip_monitor.joints import JointNameMap, JointStateError, read_joint_state
from slip_monitor.units import NS_PER_S

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
BAG_SUFFIXES = ('.mcap', '.db3')
JOINT_STATE = 'sensor_msgs/msg/JointState'
# rosbag2 metadata version that Jazzy's ros2 bag reads and writes.
BAG_VERSION = 9
METADATA_FILE = 'metadata.yaml'
_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
# CDR: a 4-byte encapsulation header (0x00 0x01 = little-endian CDR), then header.stamp (sec, nanosec).
CDR_HEADER, CDR_LE, STAMP_BYTES = 4, b'\x00\x01', 8
# libyaml's safe loader where PyYAML has it: a fleet reads thousands of metadata files.
SAFE_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


class BagFormatError(ValueError):
    """A bag that cannot be read as a JointState stream; the text names the bag and the record."""


@dataclass(frozen=True)
class JointBag:
    """A JointState stream: stamps_ns (T,) int; names (n,); positions (T, n) in the names' order; meta {str: str}."""

    stamps_ns: np.ndarray
    names: tuple
    positions: np.ndarray
    path: str = ''
    meta: dict = field(default_factory=dict)


def is_bag(path):
    """True for a folder (only a rosbag2 bag can be one) or a .mcap / .db3 file."""
    path = Path(path)
    return path.suffix in BAG_SUFFIXES or path.is_dir()


def _check_bag_folder(path):
    """A folder must hold metadata.yaml to be a bag; else one line saying what it holds instead."""
    if not path.is_dir() or (path / METADATA_FILE).exists():
        return
    storage = sorted(p.name for p in path.iterdir() if p.suffix in BAG_SUFFIXES)
    hint = (f'give its storage file instead ({", ".join(storage)})' if storage
            else f'it holds no {" or ".join(BAG_SUFFIXES)} file either')
    raise BagFormatError(f'{path}: a folder without {METADATA_FILE}, so not a rosbag2 bag; {hint}')


def write_joint_bag(path, stamps_ns, names, positions, topic='/joint_states', storage='mcap', meta=None):
    """Write JointState messages (names, positions[k]) stamped stamps_ns[k] to a new bag folder ``path``.

    storage: 'mcap' or 'sqlite3'; meta: {str: str} stored as the bag's
    custom_data. Raises ValueError if the folder exists, the shapes
    disagree or a metadata key or value is not a string.
    """
    if storage not in STORAGES:
        raise ValueError(f'storage={storage!r}; expected one of {", ".join(STORAGES)}')
    path = Path(path)
    if path.exists():
        raise ValueError(f'{path}: already exists; a bag is written to a new folder')
    stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
    positions = np.asarray(positions, dtype=np.float64)
    names = list(names)
    if positions.shape != (stamps_ns.size, len(names)):
        raise ValueError(f'positions.shape={positions.shape}; expected (T, n) = ({stamps_ns.size}, {len(names)})')
    types = _TYPESTORE.types
    JointState, Header, Time = (types[name] for name in (JOINT_STATE, 'std_msgs/msg/Header',
                                                         'builtin_interfaces/msg/Time'))
    meta = dict(meta or {})
    for key, value in meta.items():
        if not (isinstance(key, str) and isinstance(value, str)):
            raise ValueError(f'meta[{key!r}]={value!r}; rosbag2 custom_data holds strings only')
    empty = np.empty(0, dtype=np.float64)
    writer = Writer(path, version=BAG_VERSION, storage_plugin=STORAGES[storage])
    for key, value in meta.items():
        writer.set_custom_data(key, value)
    with writer:
        connection = writer.add_connection(topic, JOINT_STATE, typestore=_TYPESTORE)
        for stamp_ns, row in zip(stamps_ns.tolist(), positions):
            sec, nanosec = divmod(stamp_ns, NS_PER_S)
            msg = JointState(header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=''), name=names,
                             position=row, velocity=empty, effort=empty)
            writer.write(connection, stamp_ns, _TYPESTORE.serialize_cdr(msg, JOINT_STATE))
    return path


def read_joint_bag(path, joint_names, topic='/joint_states', optional=(), max_messages=None, custom_data=None):
    """Read the JointState messages of ``topic`` into arrays, one message at a time.

    joint_names: joints every message must have; optional: joints taken
    when the first message has them (then every message must);
    max_messages: a bag whose metadata counts more messages on the topic,
    or that yields more, is refused with BagFormatError (None: no limit), so
    memory stays bounded whatever the bag's size. Returns
    :class:`JointBag` with names = joint_names + the optional ones found
    and meta = the bag's custom_data ({} when it has none).
    Raises BagFormatError naming the bag and the record (1-based) for an
    unreadable bag, an unknown topic, a message of another type, or a
    message missing a joint or holding a non-finite value.
    """
    path = Path(path)
    _check_bag_folder(path)
    records = []
    try:
        with Reader(path) as reader:
            connections = [c for c in reader.connections if c.topic == topic]
            if not connections:
                topics = ', '.join(sorted(reader.topics)) or 'none'
                raise BagFormatError(f'{path}: no topic {topic!r} (topics: {topics})')
            for connection in connections:
                if connection.msgtype != JOINT_STATE:
                    raise BagFormatError(f'{path}: topic {topic!r} holds {connection.msgtype}; expected {JOINT_STATE}')
            counted = sum(c.msgcount for c in connections)
            if max_messages is not None and counted > max_messages:
                raise BagFormatError(f'{path}: {counted} messages on {topic}; more than the limit of {max_messages}')
            for record, (_, _, data) in enumerate(reader.messages(connections), start=1):
                if max_messages is not None and record > max_messages:
                    raise BagFormatError(f'{path}: record {record} on {topic}: more messages than the limit of '
                                         f'{max_messages}')
                records.append(data)
    except BagFormatError:
        raise
    except Exception as err:  # rosbags' ReaderError and friends, or a missing file
        raise BagFormatError(f'{path}: not a readable rosbag2 bag ({err})') from None
    if not records:
        raise BagFormatError(f'{path}: topic {topic!r} has no messages')
    first = _decode(path, topic, 1, records[0])
    names = tuple(joint_names) + tuple(n for n in optional if n in first.name)
    stamps, positions = _uniform_positions(first, records, names) or _each_position(path, topic, records, names)
    meta = read_custom_data(path) if custom_data is None else dict(custom_data)
    return JointBag(stamps_ns=stamps, names=names, positions=positions, path=str(path), meta=meta)


def _decode(path, topic, record, data):
    try:
        return _TYPESTORE.deserialize_cdr(data, JOINT_STATE)
    except Exception as err:  # rosbags raises assorted errors for corrupt CDR
        raise BagFormatError(f'{path}: record {record} on {topic}: cannot decode ({err})') from None


def _each_position(path, topic, records, names):
    """(stamps_ns (T,), positions (T, n)) decoding each message; BagFormatError naming the first bad record."""
    joint_map = JointNameMap(names)
    stamps, rows = [], []
    for record, data in enumerate(records, start=1):
        msg = _decode(path, topic, record, data)
        try:
            _, q = read_joint_state(msg, joint_map)
        except JointStateError as err:
            raise BagFormatError(f'{path}: record {record} on {topic}: {err}') from None
        stamps.append(msg.header.stamp.sec * NS_PER_S + msg.header.stamp.nanosec)
        rows.append(q)
    return np.array(stamps, dtype=np.int64), np.array(rows)


def _cdr_layout(data):
    """Byte offsets in a little-endian JointState CDR message: (positions start, [sequence count offsets])."""
    def aligned(offset, size):  # CDR aligns to the field size, counted after the 4-byte encapsulation header
        return CDR_HEADER + -(-(offset - CDR_HEADER) // size) * size

    def count(offset):
        return int.from_bytes(data[offset:offset + 4], 'little')

    offset = aligned(CDR_HEADER + STAMP_BYTES, 4)
    offset += 4 + count(offset)                         # header.frame_id
    offset = aligned(offset, 4)
    n, counts = count(offset), [offset]
    offset += 4
    for _ in range(n):                                  # name[]
        offset = aligned(offset, 4)
        offset += 4 + count(offset)
    offsets = []
    for _ in range(3):                                  # position[], velocity[], effort[]
        offset = aligned(offset, 4)
        counts.append(offset)
        values = count(offset)
        offset = aligned(offset + 4, 8) if values else offset + 4
        offsets.append(offset)
        offset += 8 * values
    return offsets[0], counts


def _uniform_positions(first, records, names):
    """(stamps_ns (T,), positions (T, n)) read as arrays when every message has the first's layout, else None.

    The usual bag (one driver, the same names every message) is read in one
    numpy pass; the bytes before the positions (names, frame_id) and every
    sequence count must equal the first message's, whose decoding by
    rosbags they are checked against. Anything else, and any missing joint
    or non-finite value, goes the message-by-message way, which names the record.
    """
    size = len(records[0])
    if records[0][:2] != CDR_LE or any(len(data) != size for data in records):
        return None
    try:
        index = [list(first.name).index(name) for name in names]
        start, counts = _cdr_layout(records[0])
    except ValueError:
        return None
    raw = np.frombuffer(b''.join(records), dtype=np.uint8).reshape(len(records), size)
    fixed = np.concatenate([raw[:, :CDR_HEADER], raw[:, CDR_HEADER + STAMP_BYTES:start]] +
                           [raw[:, c:c + 4] for c in counts], axis=1)
    width = len(first.name)
    if start + 8 * width > size or not np.array_equal(fixed, np.broadcast_to(fixed[0], fixed.shape)):
        return None
    values = np.ascontiguousarray(raw[:, start:start + 8 * width]).view('<f8')
    if not np.array_equal(values[0], np.asarray(first.position, dtype=np.float64), equal_nan=True):
        return None
    positions = values[:, index].astype(np.float64)
    if not np.all(np.isfinite(positions)):
        return None
    stamp = np.ascontiguousarray(raw[:, CDR_HEADER:CDR_HEADER + STAMP_BYTES])
    seconds, nanoseconds = stamp[:, :4].copy().view('<i4')[:, 0], stamp[:, 4:].copy().view('<u4')[:, 0]
    return seconds.astype(np.int64) * NS_PER_S + nanoseconds.astype(np.int64), positions


def read_custom_data(path):
    """The rosbag2 custom_data of a bag folder, or of the folder holding the storage file ``path``: {str: str}.

    {} when there is no metadata.yaml, when it does not list the storage
    file, or when it holds no custom_data. Raises BagFormatError naming the
    metadata file when it cannot be parsed.
    """
    path = Path(path)
    folder = path if path.is_dir() else path.parent
    metadata_path = folder / METADATA_FILE
    if not metadata_path.exists():
        return {}
    try:
        info = yaml.load(metadata_path.read_text(), Loader=SAFE_LOADER)['rosbag2_bagfile_information']
        files = {Path(name).name for name in info.get('relative_file_paths') or ()}
        custom = info.get('custom_data') or {}
        if path.is_file() and path.name not in files:
            return {}
        return {str(key): str(value) for key, value in custom.items()}
    except (OSError, yaml.YAMLError, KeyError, TypeError, AttributeError) as err:
        raise BagFormatError(f'{metadata_path}: not a readable rosbag2 metadata file ({err!r})') from None
