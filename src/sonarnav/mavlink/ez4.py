"""The LV-MaxSonar-EZ4's serial output: a frame parser and a reader over pyserial.

The EZ series sends each range reading on its TX pin (pin 5) as RS232-format serial
(inverted logic levels: a TTL UART needs an inverter between them), 9600 baud, 8 data
bits, no parity, one stop bit. A reading is 5 bytes: ``R``, three ASCII digits giving
the range in whole inches (000–255), then a carriage return (0x0D); in free-run about
20 a second (one every 49 ms). The sensor reports 6 in for anything nearer than 6 in,
so a value below 6 is not one it sends; 254 and 255 are its "no target" (the range
ends at 254 in, about 6.45 m).

* ``FrameParser``: bytes in, inch values out, incrementally (a frame may be split
  across reads); it skips what is not a frame, resynchronises on the next ``R`` and
  counts every frame or byte it drops, one counter per reason (``FrameParser.counts``).
* ``inches_to_m`` and ``stack_range``: the inch value in metres, "no target" as nan
  (the on-board stack's "no echo": ``types.Measurement.range_m``), then the range the
  stack takes for a sonar configured by a ``SonarConfig``.
* ``EZ4Reader``: one sonar's serial port, opened with ``serial.serial_for_url`` (so a
  device path, or pyserial's ``loop://`` in tests), and its readings stamped on a clock
  (``time.monotonic`` unless told otherwise).

pyserial is imported only when a reader opens its port: the parser and the conversions
need nothing but sonarnav. Nothing here is global: each parser and reader keeps its own
state and counters.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from sonarnav.config import SonarConfig

INCH_M = 0.0254            # m: the inch, exactly
BAUD = 9600                # the EZ series' fixed rate (8N1)
FRAME_BYTES = 5            # b"R" + 3 digits + b"\r"
BITS_PER_BYTE = 10         # 8N1: a start bit, 8 data bits, a stop bit
MIN_INCHES = 6             # the least value the sensor sends (anything nearer reads 6)
MAX_INCHES = 255           # the greatest value the sensor sends
NO_TARGET_INCHES = 254     # from this value up: no target (nan)
SERIAL_SONARS = ("forward", "pan")   # the sonars the companion can read over serial

_START, _CR = ord("R"), 0x0D
_DIGITS = range(ord("0"), ord("9") + 1)

# FrameParser.counts: what was accepted and, per reason, what was dropped
COUNTERS = ("readings", "no_target", "noise_bytes", "malformed", "unterminated",
            "out_of_range")


def inches_to_m(inches: int, no_target_in: int = NO_TARGET_INCHES) -> float:
    """The range (m) of an EZ4 value ``inches`` (whole inches): ``inches · 0.0254``, or
    nan (no target, the stack's "no echo") from ``no_target_in`` (in) up."""
    return math.nan if inches >= no_target_in else inches * INCH_M


def stack_range(range_m: float, config: SonarConfig) -> float:
    """The range (m) the on-board stack takes for an EZ4 range ``range_m`` (m, nan = no
    target) on a sonar configured by ``config``: nan stays nan; a range beyond
    ``config.max_range_m`` is nan too (no echo as far as the stack models the sonar, so
    the beam is free out to its end, not blocked at it); one below
    ``config.min_range_m`` reads ``min_range_m``, as the simulated sonar's does."""
    if not range_m <= config.max_range_m:
        return math.nan
    return max(range_m, config.min_range_m)


class FrameParser:
    """Incremental parser of the EZ4's serial frames (module docstring).

    ``feed(data)`` takes any bytes as they came off the port and returns the frames
    completed in them as ``(inches, end)``: the value (whole inches, 6–255) and the
    index in ``data`` of the frame's carriage return. A frame begun in one ``feed`` is
    finished in the next.

    ``counts`` (a ``Counter``, keys ``COUNTERS``): ``readings`` frames accepted, of which
    ``no_target`` at or above ``no_target_in``; dropped: ``noise_bytes`` bytes outside a
    frame (before an ``R``, or after a dropped frame until the next ``R``),
    ``malformed`` frames with a byte other than a digit where a digit was due,
    ``unterminated`` frames of three digits not followed by the carriage return,
    ``out_of_range`` frames whose value is below 6 or above 255. A dropped frame's
    bytes are counted in its reason, not as noise. An ``R`` where a digit or the
    carriage return was due drops the frame it cuts short and begins the next one.
    """

    def __init__(self, no_target_in: int = NO_TARGET_INCHES) -> None:
        self.no_target_in = no_target_in
        self.counts: Counter[str] = Counter({name: 0 for name in COUNTERS})
        self._digits: list[int] | None = None    # None: hunting for an R

    @property
    def in_frame(self) -> bool:
        """Whether a frame has begun and is not finished yet."""
        return self._digits is not None

    def feed(self, data: bytes) -> list[tuple[int, int]]:
        """The frames completed in ``data``: ``(inches, index of the carriage return)``."""
        frames = []
        for i, byte in enumerate(data):
            digits = self._digits
            if digits is None:
                if byte == _START:
                    self._digits = []
                else:
                    self.counts["noise_bytes"] += 1
            elif len(digits) < 3:
                if byte in _DIGITS:
                    digits.append(byte - _DIGITS.start)
                else:
                    self._drop("malformed", restart=byte == _START)
            elif byte == _CR:
                self._digits = None
                inches = digits[0] * 100 + digits[1] * 10 + digits[2]
                if not MIN_INCHES <= inches <= MAX_INCHES:
                    self.counts["out_of_range"] += 1
                    continue
                self.counts["readings"] += 1
                if inches >= self.no_target_in:
                    self.counts["no_target"] += 1
                frames.append((inches, i))
            else:
                self._drop("unterminated", restart=byte == _START)
        return frames

    def _drop(self, reason: str, restart: bool) -> None:
        self.counts[reason] += 1
        self._digits = [] if restart else None


@dataclass(frozen=True)
class EZ4Reading:
    """One reading of an EZ4 on serial: ``t_s`` when its carriage return came in (s, on
    the reader's clock), the ``sonar`` it is, the value ``inches`` as sent (whole
    inches) and its ``range_m`` (m, nan = no target)."""

    t_s: float
    sonar: str
    inches: int
    range_m: float


class EZ4Reader:
    """One EZ4's serial output, read with pyserial (module docstring).

    ``url``: what ``serial.serial_for_url`` opens (a device such as ``/dev/ttyUSB0``,
    or ``loop://``), at ``baud`` (9600) 8N1; ``sonar``: the name its readings carry;
    ``timeout_s``: how long a ``poll`` waits for a first byte (s; 0: it never waits);
    ``clock``: the time stamps' clock (s). Opening fails with ``PortError`` (a
    ``ValueError``), pyserial missing with ``ImportError``.

    ``poll()`` returns the readings completed by what the port holds now; iterating
    yields readings until a ``poll`` finds no byte (with ``timeout_s`` 0: until the
    port holds nothing more). Each reading is stamped with the clock when its read
    returned, less the transmission time of the bytes that came after its carriage
    return in the same read (``BITS_PER_BYTE / baud`` s a byte); the delays before the
    bytes reach the host (a USB adapter's latency timer, the sensor's own measuring
    time) are not taken off.
    """

    def __init__(self, url: str, *, sonar: str = "forward", baud: int = BAUD,
                 timeout_s: float = 0.0, no_target_in: int = NO_TARGET_INCHES,
                 clock: Callable[[], float] = time.monotonic) -> None:
        import serial

        self.url, self.sonar, self.baud, self.clock = url, sonar, baud, clock
        self.no_target_in = no_target_in
        self.byte_s = BITS_PER_BYTE / baud
        self.parser = FrameParser(no_target_in)
        self.bytes_read = 0
        try:
            self.port = serial.serial_for_url(
                url, baudrate=baud, bytesize=serial.EIGHTBITS, parity=serial.PARITY_NONE,
                stopbits=serial.STOPBITS_ONE, timeout=timeout_s)
        except (OSError, ValueError, LookupError) as exc:
            raise PortError(f"cannot open {url!r} at {baud} baud: {exc}") from None

    @property
    def counts(self) -> dict[str, int]:
        """The parser's counters (``FrameParser``) and ``bytes`` read in all."""
        return {"bytes": self.bytes_read, **self.parser.counts}

    def poll(self) -> list[EZ4Reading]:
        """The readings completed by the bytes the port holds now (waiting at most
        ``timeout_s`` for a first one)."""
        return self._readings(self._read())

    def __iter__(self) -> Iterator[EZ4Reading]:
        while data := self._read():
            yield from self._readings(data)

    def _read(self) -> bytes:
        data = self.port.read(max(self.port.in_waiting, 1))
        self.bytes_read += len(data)
        return bytes(data)

    def _readings(self, data: bytes) -> list[EZ4Reading]:
        if not data:
            return []
        now = self.clock()
        last = len(data) - 1
        return [EZ4Reading(now - (last - end) * self.byte_s, self.sonar, inches,
                           inches_to_m(inches, self.no_target_in))
                for inches, end in self.parser.feed(data)]

    def close(self) -> None:
        """Close the port."""
        self.port.close()

    def __enter__(self) -> EZ4Reader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class PortError(ValueError):
    """A serial port that cannot be opened (the message names it and why)."""
