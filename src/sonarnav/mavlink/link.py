"""MAVLink 2 endpoints: ``connect(url)`` over pymavlink's ``mavutil`` (``udpin:``,
``udpout:``, ``tcp:``, ``tcpin:``, a serial device with a baud rate) and ``memory_pair``,
two endpoints in one process that hand each other the same packed bytes, parsed by the
same pymavlink parser: the in-process reference of a MAVLink flight.

A ``Link`` sends messages built with its ``mav`` (``link.mav.heartbeat_encode(...)``)
and receives parsed messages, one at a time; bytes that are not MAVLink come out as
pymavlink's ``BAD_DATA`` and are counted (``bad_data``), never raised.

MAVLink 2 message signing (``Link.sign``, pymavlink's own): with a 32-byte secret key
(``load_key``: a file of exactly 32 bytes) every message sent is signed, and every
message received that is unsigned, signed with another key or replayed (a signature
timestamp not newer than the last of its stream) is refused by the parser and counted
(``refused``), never delivered.
"""

from __future__ import annotations

import collections
import os
import time
from collections.abc import Callable
from typing import Any

os.environ.setdefault("MAVLINK20", "1")     # before pymavlink picks its protocol version

from pymavlink import mavutil

mavutil.set_dialect("common")
mavlink = mavutil.mavlink

VEHICLE_ID = (1, mavlink.MAV_COMP_ID_AUTOPILOT1)
COMPANION_ID = (1, mavlink.MAV_COMP_ID_ONBOARD_COMPUTER)


KEY_BYTES = 32
SIGNATURE_REFUSED = "Invalid signature"      # pymavlink's BAD_DATA reason


class KeyFileError(ValueError):
    """A signing key file that cannot be read or is not 32 bytes."""


def load_key(path: str) -> bytes:
    """The secret key of the file ``path``: exactly 32 bytes, taken as they are (make
    one with ``head -c 32 /dev/urandom > FILE``); ``KeyFileError`` otherwise."""
    try:
        with open(path, "rb") as f:
            key = f.read(KEY_BYTES + 1)
    except OSError as exc:
        raise KeyFileError(f"cannot read {path}: {exc.strerror or exc}") from None
    if len(key) != KEY_BYTES:
        size = f"{len(key)} bytes" if len(key) <= KEY_BYTES else "more than 32 bytes"
        raise KeyFileError(f"{path} holds {size}; a MAVLink 2 signing key is exactly "
                           f"{KEY_BYTES} bytes (head -c 32 /dev/urandom > {path})")
    return key


class Link:
    """One end of a MAVLink connection (module docstring)."""

    def __init__(self, mav, describe: str) -> None:
        self.mav = mav
        self.describe = describe
        self.sent = self.received = self.bad_data = self.refused = 0
        self.signed = False

    def sign(self, key: bytes, link_id: int = 0) -> None:
        """Sign what is sent with ``key`` and refuse every message received that is not
        signed with it (module docstring)."""
        if len(key) != KEY_BYTES:
            raise KeyFileError(f"a MAVLink 2 signing key is {KEY_BYTES} bytes, not {len(key)}")
        signing = self.mav.signing
        signing.secret_key, signing.sign_outgoing, signing.link_id = key, True, link_id
        signing.allow_unsigned_callback = _refuse_unsigned
        epoch_2015 = 1420070400            # MAVLink's signing time: 10 µs since 2015
        signing.timestamp = max(signing.timestamp,
                                int((max(time.time(), epoch_2015) - epoch_2015) * 100_000))
        self.signed = True

    def send(self, msg) -> None:
        self.mav.send(msg)
        self.sent += 1

    def recv(self, timeout: float) -> Any:
        """The next message, waiting at most ``timeout`` (s); None if there was none.
        Malformed bytes are counted in ``bad_data`` and skipped."""
        deadline = time.monotonic() + timeout
        while True:
            msg = self._next(max(deadline - time.monotonic(), 0.0))
            if msg is None:
                return None
            if msg.get_type() == "BAD_DATA":
                if getattr(msg, "reason", "") == SIGNATURE_REFUSED:
                    self.refused += 1
                else:
                    self.bad_data += 1
                continue
            self.received += 1
            return msg

    def _next(self, timeout: float):
        raise NotImplementedError

    def close(self) -> None:
        pass


def _refuse_unsigned(mav, msg_id: int) -> bool:
    """pymavlink's ``allow_unsigned_callback``: refuse every one (pymavlink counts them
    in ``signing.reject_count``)."""
    return False


class MavutilLink(Link):
    """A ``mavutil`` connection.

    Over UDP every datagram is parsed on its own, from a fresh parser state: mavutil
    feeds all datagrams, whoever sent them, into one byte stream, so that a datagram
    from another sender ending in what looks like the start of a frame swallowed the
    peer's next message (one stray packet on the port could cost a lockstep answer).
    A MAVLink frame never spans two datagrams."""

    def __init__(self, url: str, system: tuple[int, int], baud: int = 57600) -> None:
        self.connection = mavutil.mavlink_connection(
            url, baud=baud, source_system=system[0], source_component=system[1],
            dialect="common", robust_parsing=True, autoreconnect=True)
        super().__init__(self.connection.mav, url)
        self.datagrams = isinstance(self.connection, mavutil.mavudp)
        self._parsed: collections.deque = collections.deque()

    def sign(self, key: bytes, link_id: int = 0) -> None:
        super().sign(key, link_id)      # checks the key; then pymavlink's own set-up
        self.connection.setup_signing(key, sign_outgoing=True,
                                      allow_unsigned_callback=_refuse_unsigned,
                                      link_id=link_id)

    def _next(self, timeout: float):
        if not self.datagrams:
            return self.connection.recv_match(blocking=timeout > 0, timeout=timeout or None)
        deadline = time.monotonic() + timeout
        while not self._parsed:
            data = self.connection.recv()            # one datagram, b"" if none waits
            if not data:
                left = deadline - time.monotonic()
                if left <= 0 or not self.connection.select(left):
                    return None
                continue
            mav = self.mav                            # a fresh parser for each datagram
            mav.buf, mav.buf_index = bytearray(), 0
            mav.expected_length = mavlink.HEADER_LEN_V1 + 2
            for msg in mav.parse_buffer(data) or ():
                if msg.get_type() != "BAD_DATA":
                    self.connection.post_message(msg)  # mavutil's bookkeeping, as recv_match
                self._parsed.append(msg)
        return self._parsed.popleft()

    def close(self) -> None:
        self.connection.close()


class MemoryLink(Link):
    """One of the two ends of ``memory_pair``. When its inbox is empty, ``recv`` calls
    ``pump`` (the other side's turn) before giving up."""

    def __init__(self, system: tuple[int, int]) -> None:
        self.inbox: collections.deque = collections.deque()
        self.peer: MemoryLink | None = None
        self.pump: Callable[[], None] | None = None
        mav = mavlink.MAVLink(self, srcSystem=system[0], srcComponent=system[1])
        mav.robust_parsing = True
        super().__init__(mav, "memory")

    def write(self, data: bytes) -> None:          # pymavlink's MAVLink.send writes here
        assert self.peer is not None
        for msg in self.peer.mav.parse_buffer(bytes(data)) or ():
            self.peer.inbox.append(msg)

    def _next(self, timeout: float):
        if not self.inbox and self.pump is not None:
            self.pump()
        return self.inbox.popleft() if self.inbox else None


def memory_pair(a: tuple[int, int], b: tuple[int, int]) -> tuple[MemoryLink, MemoryLink]:
    """Two connected in-process endpoints with system/component ids ``a`` and ``b``."""
    first, second = MemoryLink(a), MemoryLink(b)
    first.peer, second.peer = second, first
    return first, second


def connect(url: str, system: tuple[int, int], baud: int = 57600) -> MavutilLink:
    """A ``mavutil`` connection to ``url`` as MAVLink system/component ``system``."""
    return MavutilLink(url, system, baud)
