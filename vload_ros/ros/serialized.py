"""Preserialized message templates: publish fixed-layout messages without per-tick conversion.

rclpy converts a Python message to its C form on every ``publish`` (tens of microseconds for the
nested geometry messages); publishing the CDR bytes directly costs less than half. The layouts of
the node's messages never change while it runs (same frame ids, same array lengths), so each is
serialized once by rclpy itself with sentinel values in the fields that change; the byte offsets
of those sentinels are then the places to patch each tick. A subscriber therefore decodes exactly
the message rclpy would have published (a test compares them; only CDR padding bytes, which carry
no data, may differ).
"""
from __future__ import annotations

import struct
from typing import Callable, Sequence

from rclpy.serialization import serialize_message

_STAMP_SEC = 0x5A3C_1E0F
_STAMP_NSEC = 0x1B2D_3F41


def _sentinel(i: int) -> float:
    # Distinct, finite, and with byte patterns that do not occur elsewhere in small messages.
    return -1.234_567_890_123e-3 * (1.0 + 0.017 * i) - 9.87e-301


class MessageTemplate:
    """CDR bytes of ``msg`` with patchable stamp and float64 fields.

    ``doubles`` are setters ``f(msg, value)`` of the float64 fields to patch, in the order their
    values are given to :meth:`set`. ``block`` optionally names a bytes field of fixed length
    (``(setter, size)``) to patch as a whole (a PointCloud2's data).
    """

    def __init__(self, msg, doubles: Sequence[Callable] = (), block=None,
                 stamp: Callable | None = None) -> None:
        stamp = stamp or (lambda m: m.header.stamp)
        st = stamp(msg)
        st.sec, st.nanosec = _STAMP_SEC, _STAMP_NSEC
        for i, setter in enumerate(doubles):
            setter(msg, _sentinel(i))
        block_pattern = None
        if block is not None:
            setter, size = block
            block_pattern = bytes((i * 7 + 3) % 251 for i in range(size))
            setter(msg, block_pattern)
        self.buffer = bytearray(serialize_message(msg))
        self._stamp_offset = self._find(struct.pack('<iI', _STAMP_SEC, _STAMP_NSEC), 'stamp')
        self._offsets = [self._find(struct.pack('<d', _sentinel(i)), f'field {i}')
                         for i in range(len(doubles))]
        self._block = None
        if block_pattern is not None:
            self._block = (self._find(block_pattern, 'block'), len(block_pattern))
        self._pack_doubles = struct.Struct('<d').pack_into

    def _find(self, pattern: bytes, what: str) -> int:
        first = self.buffer.find(pattern)
        if first < 0 or self.buffer.find(pattern, first + 1) >= 0:
            raise ValueError(f'cannot locate the {what} in the serialized template')
        return first

    def set_stamp(self, sec: int, nanosec: int) -> None:
        """Write the header stamp."""
        struct.pack_into('<iI', self.buffer, self._stamp_offset, sec, nanosec)

    def set(self, index: int, value: float) -> None:
        """Write float64 field ``index``."""
        self._pack_doubles(self.buffer, self._offsets[index], value)

    def set_block(self, data) -> None:
        """Write the fixed-size bytes block (``len(data)`` must equal its size)."""
        offset, size = self._block
        if len(data) != size:
            raise ValueError(f'block must be {size} bytes, got {len(data)}')
        self.buffer[offset:offset + size] = data

    def bytes(self) -> bytes:
        """The message as CDR bytes, ready for ``Publisher.publish``."""
        return bytes(self.buffer)
