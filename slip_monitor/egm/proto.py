"""The EGM protocol's messages (ABB ``egm.proto``, protocol V1.1, package ``abb.egm``, proto2) as protobuf classes.

The classes are built at import time from a ``FileDescriptorProto``
assembled here, so no ``protoc`` is needed. Names, types and field numbers
follow ABB's ``egm.proto``. Fields added by later RobotWare releases
arrive as unknown fields and are ignored, so newer controllers decode the
same way.
"""

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

PACKAGE = 'abb.egm'

# (label, type, name, number): a scalar type by its proto name, an enum or
# message by its name in _ENUMS / _MESSAGES.
_MESSAGES = {
    'EgmHeader': (
        ('optional', 'uint32', 'seqno', 1),
        ('optional', 'uint32', 'tm', 2),
        ('optional', 'EgmHeader.MessageType', 'mtype', 3),
    ),
    'EgmCartesian': (
        ('required', 'double', 'x', 1),
        ('required', 'double', 'y', 2),
        ('required', 'double', 'z', 3),
    ),
    'EgmQuaternion': (
        ('required', 'double', 'u0', 1),
        ('required', 'double', 'u1', 2),
        ('required', 'double', 'u2', 3),
        ('required', 'double', 'u3', 4),
    ),
    'EgmEuler': (
        ('required', 'double', 'x', 1),
        ('required', 'double', 'y', 2),
        ('required', 'double', 'z', 3),
    ),
    'EgmClock': (
        ('required', 'uint64', 'sec', 1),
        ('required', 'uint64', 'usec', 2),
    ),
    'EgmPose': (
        ('optional', 'EgmCartesian', 'pos', 1),
        ('optional', 'EgmQuaternion', 'orient', 2),
        ('optional', 'EgmEuler', 'euler', 3),
    ),
    'EgmCartesianSpeed': (
        ('repeated', 'double', 'value', 1),
    ),
    'EgmJoints': (
        ('repeated', 'double', 'joints', 1),
    ),
    'EgmExternalJoints': (
        ('repeated', 'double', 'joints', 1),
    ),
    'EgmPlanned': (
        ('optional', 'EgmJoints', 'joints', 1),
        ('optional', 'EgmPose', 'cartesian', 2),
        ('optional', 'EgmJoints', 'externalJoints', 3),
        ('optional', 'EgmClock', 'time', 4),
    ),
    'EgmSpeedRef': (
        ('optional', 'EgmJoints', 'joints', 1),
        ('optional', 'EgmCartesianSpeed', 'cartesians', 2),
        ('optional', 'EgmJoints', 'externalJoints', 3),
    ),
    'EgmFeedBack': (
        ('optional', 'EgmJoints', 'joints', 1),
        ('optional', 'EgmPose', 'cartesian', 2),
        ('optional', 'EgmJoints', 'externalJoints', 3),
        ('optional', 'EgmClock', 'time', 4),
    ),
    'EgmMotorState': (
        ('required', 'EgmMotorState.MotorStateType', 'state', 1),
    ),
    'EgmMCIState': (
        ('required', 'EgmMCIState.MCIStateType', 'state', 1),
    ),
    'EgmRapidCtrlExecState': (
        ('required', 'EgmRapidCtrlExecState.RapidCtrlExecStateType', 'state', 1),
    ),
    'EgmTestSignals': (
        ('repeated', 'double', 'signals', 1),
    ),
    'EgmMeasuredForce': (
        ('repeated', 'double', 'force', 1),
    ),
    'EgmRobot': (
        ('optional', 'EgmHeader', 'header', 1),
        ('optional', 'EgmFeedBack', 'feedBack', 2),
        ('optional', 'EgmPlanned', 'planned', 3),
        ('optional', 'EgmMotorState', 'motorState', 4),
        ('optional', 'EgmMCIState', 'mciState', 5),
        ('optional', 'bool', 'mciConvergenceMet', 6),
        ('optional', 'EgmTestSignals', 'testSignals', 7),
        ('optional', 'EgmRapidCtrlExecState', 'rapidExecState', 8),
        ('optional', 'EgmMeasuredForce', 'measuredForce', 9),
        ('optional', 'double', 'utilizationRate', 10),
    ),
    'EgmSensor': (
        ('optional', 'EgmHeader', 'header', 1),
        ('optional', 'EgmPlanned', 'planned', 2),
        ('optional', 'EgmSpeedRef', 'speedRef', 3),
    ),
}

# Nested enums, keyed 'Message.Enum'; the first value is the proto2 default.
_ENUMS = {
    'EgmHeader.MessageType': (
        ('MSGTYPE_UNDEFINED', 0), ('MSGTYPE_COMMAND', 1), ('MSGTYPE_DATA', 2),
        ('MSGTYPE_CORRECTION', 3), ('MSGTYPE_PATH_CORRECTION', 4)),
    'EgmMotorState.MotorStateType': (
        ('MOTORS_UNDEFINED', 0), ('MOTORS_ON', 1), ('MOTORS_OFF', 2)),
    'EgmMCIState.MCIStateType': (
        ('MCI_UNDEFINED', 0), ('MCI_ERROR', 1), ('MCI_STOPPED', 2), ('MCI_RUNNING', 3)),
    'EgmRapidCtrlExecState.RapidCtrlExecStateType': (
        ('RAPID_UNDEFINED', 0), ('RAPID_STOPPED', 1), ('RAPID_RUNNING', 2)),
}

_F = descriptor_pb2.FieldDescriptorProto
_SCALARS = {'double': _F.TYPE_DOUBLE, 'uint32': _F.TYPE_UINT32, 'uint64': _F.TYPE_UINT64, 'bool': _F.TYPE_BOOL}
_LABELS = {'optional': _F.LABEL_OPTIONAL, 'required': _F.LABEL_REQUIRED, 'repeated': _F.LABEL_REPEATED}


def egm_file_descriptor():
    """The ``egm.proto`` description as a ``FileDescriptorProto`` (proto2, package abb.egm)."""
    proto = descriptor_pb2.FileDescriptorProto(name='abb/egm.proto', package=PACKAGE, syntax='proto2')
    for message_name, fields_ in _MESSAGES.items():
        message = proto.message_type.add(name=message_name)
        for enum_key, values in _ENUMS.items():
            owner, _, enum_name = enum_key.partition('.')
            if owner == message_name:
                enum = message.enum_type.add(name=enum_name)
                for value_name, number in values:
                    enum.value.add(name=value_name, number=number)
        for label, type_name, name, number in fields_:
            entry = message.field.add(name=name, number=number, label=_LABELS[label])
            if type_name in _SCALARS:
                entry.type = _SCALARS[type_name]
            else:
                entry.type = _F.TYPE_ENUM if type_name in _ENUMS else _F.TYPE_MESSAGE
                entry.type_name = f'.{PACKAGE}.{type_name}'
    return proto


def _message_class_factory(pool):
    """The factory descriptor -> message class, with whichever API this protobuf has.

    ``message_factory.GetMessageClass`` is missing from protobuf 3.21
    (Ubuntu 24.04's; PyPI 4.21.12), which has only
    ``MessageFactory.GetPrototype``; today's releases have only the former.
    """
    get_message_class = getattr(message_factory, 'GetMessageClass', None)
    if get_message_class is not None:
        return get_message_class
    return message_factory.MessageFactory(pool).GetPrototype


def _build_classes():
    pool = descriptor_pool.DescriptorPool()
    pool.Add(egm_file_descriptor())
    make_class = _message_class_factory(pool)
    return {name: make_class(pool.FindMessageTypeByName(f'{PACKAGE}.{name}')) for name in _MESSAGES}



CLASSES = _build_classes()
EgmRobot = CLASSES['EgmRobot']
EgmSensor = CLASSES['EgmSensor']
EgmHeader = CLASSES['EgmHeader']
