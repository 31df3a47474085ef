"""Cyclone DDS ``IdlStruct`` mirrors of the contract's message types.

Built from each message class's ``FIELDS`` with the ROS 2 mangled type name
(``sensor_msgs::msg::dds_::JointState_``), final extensibility and XCDR1, the
layout ``rmw_cyclonedds_cpp`` registers, so a stock ROS 2 node on the same
domain matches these topics.  Only the DDS backend imports this module (it
needs the ``cyclonedds`` package).
"""
from __future__ import annotations

from typing import Any

from .msg import MSG_TYPES

_CACHE: dict[str, Any] = {}


def idl_type(ros_type: str) -> Any:
    """The ``IdlStruct`` class for ``ros_type`` (e.g. ``'sensor_msgs/msg/JointState'``)."""
    if ros_type in _CACHE:
        return _CACHE[ros_type]
    if ros_type not in MSG_TYPES:
        raise ValueError(f'unknown message type {ros_type!r}')
    import cyclonedds.idl as idl
    import cyclonedds.idl.types as idlt

    prim = {'int32': idlt.int32, 'uint32': idlt.uint32, 'uint8': idlt.uint8, 'float64': idlt.float64,
            'bool': bool, 'string': str}

    def resolve(kind: str) -> Any:
        if kind.endswith('[]'):
            return idlt.sequence[resolve(kind[:-2])]
        if '/' in kind:
            return idl_type(kind)
        return prim[kind]

    cls = MSG_TYPES[ros_type]
    fields = {name: resolve(kind) for name, kind in cls.FIELDS}
    _CACHE[ros_type] = idl.make_idl_struct(cls.__name__ + '_', cls.DDS_TYPE, fields)
    return _CACHE[ros_type]
