"""The LV-MaxSonar-EZ4's serial output (``mavlink.ez4``): the frame parser on recorded
byte streams (split at every byte, noise, malformed and out-of-range values, no target,
a missing carriage return) and its counters; the reader through pyserial's ``loop://``;
the companion taking its forward sonar from serial; the ``companion`` options."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sonarnav.config import Config, SonarConfig
from sonarnav.mavlink import ez4
from sonarnav.mavlink.ez4 import EZ4Reader, EZ4Reading, FrameParser, inches_to_m, stack_range

serial = pytest.importorskip("serial")

# Free run in front of a wall being approached, then open space (the sensor's 254 and
# 255: no target), then a target at the 6 in minimum: 15 frames as the sensor sends them.
RECORDED = (b"R087\rR086\rR086\rR085\rR084\rR083\rR083\rR082\r"
            b"R254\rR255\rR254\r"
            b"R006\rR006\rR007\rR100\r")
RECORDED_INCHES = [87, 86, 86, 85, 84, 83, 83, 82, 254, 255, 254, 6, 6, 7, 100]


def parse(*chunks: bytes, parser: FrameParser | None = None):
    """The values and the absolute positions of their carriage returns, over ``chunks``
    fed one after another to one parser."""
    parser = parser if parser is not None else FrameParser()
    out, offset = [], 0
    for chunk in chunks:
        out += [(inches, offset + end) for inches, end in parser.feed(chunk)]
        offset += len(chunk)
    return out, parser


def counts(**nonzero):
    return {name: nonzero.get(name, 0) for name in ez4.COUNTERS}


# ------------------------------------------------------------------------ the parser

def test_a_recorded_stream_gives_every_value_at_its_carriage_return():
    frames, parser = parse(RECORDED)
    assert [inches for inches, _ in frames] == RECORDED_INCHES
    assert [end for _, end in frames] == [5 * k + 4 for k in range(15)]
    assert RECORDED[frames[0][1]] == 0x0D
    assert dict(parser.counts) == counts(readings=15, no_target=3)
    assert not parser.in_frame


def test_a_frame_split_at_any_byte_boundary_parses_the_same():
    whole, _ = parse(RECORDED)
    for i in range(len(RECORDED) + 1):
        assert parse(RECORDED[:i], RECORDED[i:])[0] == whole, i
    for i in range(0, len(RECORDED) + 1, 3):              # three pieces
        for j in range(i, len(RECORDED) + 1):
            assert parse(RECORDED[:i], RECORDED[i:j], RECORDED[j:])[0] == whole, (i, j)
    frames, parser = parse(*(RECORDED[k:k + 1] for k in range(len(RECORDED))))
    assert frames == whole and dict(parser.counts) == counts(readings=15, no_target=3)


def test_a_partial_frame_waits_for_the_rest():
    parser = FrameParser()
    assert parser.feed(b"R08") == [] and parser.in_frame
    assert parser.feed(b"7") == [] and parser.in_frame
    assert parser.feed(b"\r") == [(87, 0)] and not parser.in_frame


def test_noise_before_between_and_inside_frames_is_skipped_and_counted():
    # power-up garbage, then a frame; line noise between frames; a frame broken by a
    # noise byte (dropped), after which the parser waits for the next R
    stream = (b"\x00\xff\x13" b"R120\r" b"\n\x80" b"R119\r" b"R1\xfe8\r" b"R117\r")
    frames, parser = parse(stream)
    assert [inches for inches, _ in frames] == [120, 119, 117]
    # noise: 3 + 2 bytes, and the "8\r" after the broken frame
    assert dict(parser.counts) == counts(readings=3, noise_bytes=7, malformed=1)


def test_an_r_inside_a_frame_drops_it_and_starts_the_next():
    frames, parser = parse(b"R1R120\r" b"R12R119\r" b"R118R117\r")
    assert [inches for inches, _ in frames] == [120, 119, 117]
    assert dict(parser.counts) == counts(readings=3, malformed=2, unterminated=1)


@pytest.mark.parametrize("frame", [b"R1a3\r", b"R-12\r", b"R 12\r", b"R12\r", b"R\r",
                                   b"R1.5\r", b"r123\r"])
def test_malformed_values_are_dropped(frame):
    frames, parser = parse(frame + b"R042\r")
    assert frames == [(42, len(frame) + 4)]
    reason = "noise_bytes" if frame.startswith(b"r") else "malformed"
    assert parser.counts[reason] >= 1 and parser.counts["readings"] == 1
    assert parser.counts["out_of_range"] == parser.counts["unterminated"] == 0


@pytest.mark.parametrize("value", [b"256", b"300", b"999", b"000", b"005"])
def test_values_outside_6_to_255_are_dropped_as_out_of_range(value):
    frames, parser = parse(b"R" + value + b"\rR006\rR255\r")
    assert [inches for inches, _ in frames] == [6, 255]
    assert dict(parser.counts) == counts(readings=2, no_target=1, out_of_range=1)


def test_a_missing_carriage_return_drops_the_frame():
    # the next frame right after the digits; a fourth digit; a line feed instead
    frames, parser = parse(b"R123R124\r" b"R1234\r" b"R125\n" b"R126\r")
    assert [inches for inches, _ in frames] == [124, 126]
    assert dict(parser.counts) == counts(readings=2, unterminated=3, noise_bytes=1)


def test_no_target_is_a_reading_with_no_range():
    frames, parser = parse(b"R253\rR254\rR255\r")
    assert [inches for inches, _ in frames] == [253, 254, 255]
    assert parser.counts["no_target"] == 2
    assert inches_to_m(253) == 253 * 0.0254
    assert math.isnan(inches_to_m(254)) and math.isnan(inches_to_m(255))
    assert inches_to_m(254, no_target_in=255) == 254 * 0.0254


@given(st.lists(st.tuples(st.integers(6, 255),
                          st.binary(max_size=8).map(lambda b: b.replace(b"R", b""))),
                max_size=20),
       st.integers(1, 7))
def test_frames_among_noise_without_r_are_all_found(frames, chunk):
    stream = b"".join(b"R%03d\r" % inches + noise for inches, noise in frames)
    found, parser = parse(*(stream[k:k + chunk] for k in range(0, len(stream), chunk)))
    assert [inches for inches, _ in found] == [inches for inches, _ in frames]
    assert parser.counts["noise_bytes"] == sum(len(noise) for _, noise in frames)
    assert parser.counts["readings"] == len(frames)


def test_each_parser_keeps_its_own_state():
    a, b = FrameParser(), FrameParser()
    a.feed(b"R12")
    assert b.feed(b"3\r") == [] and b.counts["noise_bytes"] == 2
    assert a.feed(b"3\r") == [(123, 1)]


# ------------------------------------------------------------------------ the ranges

def test_inches_become_the_ranges_the_simulated_sonar_reports():
    config = SonarConfig()
    for inches in range(6, 241):       # 6 in .. 20 ft: the simulated EZ4's range
        r = stack_range(inches_to_m(inches), config)
        simulated = min(max(round(inches * 0.0254 / config.quantum_m) * config.quantum_m,
                            config.min_range_m), config.max_range_m)
        assert r == simulated, inches
    assert stack_range(inches_to_m(6), config) == config.min_range_m
    assert stack_range(inches_to_m(240), config) == config.max_range_m
    for inches in range(241, 256):     # beyond the configured range: no echo in it
        assert math.isnan(stack_range(inches_to_m(inches), config)), inches
    assert math.isnan(stack_range(math.nan, config))


# ------------------------------------------------------------------------ the reader

class Clock:
    def __init__(self, t=100.0):
        self.t = t

    def __call__(self):
        return self.t


def test_the_reader_reads_frames_written_into_a_loop_port():
    clock = Clock()
    with EZ4Reader("loop://", sonar="forward", clock=clock) as reader:
        port = reader.port
        assert (port.baudrate, port.bytesize, port.parity, port.stopbits) == \
            (9600, serial.EIGHTBITS, serial.PARITY_NONE, serial.STOPBITS_ONE)
        assert reader.poll() == []
        port.write(b"\x00R100\rR25")
        first = reader.poll()
        byte_s = 10 / 9600      # the "R25" after its carriage return took 3 byte times
        assert first == [EZ4Reading(100.0 - 3 * byte_s, "forward", 100, 2.54)]
        clock.t = 100.049
        port.write(b"4\rR083\r")
        second = reader.poll()
        assert [(r.inches, r.t_s) for r in second] == [(254, 100.049 - 5 * byte_s),
                                                        (83, 100.049)]
        assert math.isnan(second[0].range_m) and second[1].range_m == 83 * 0.0254
        assert reader.counts == {"bytes": 16, **counts(readings=3, no_target=1,
                                                        noise_bytes=1)}
    assert not port.is_open


def test_iterating_a_reader_yields_every_reading_until_the_port_is_empty():
    with EZ4Reader("loop://", sonar="pan", clock=Clock(5.0)) as reader:
        reader.port.write(RECORDED[:33])
        reader.port.write(RECORDED[33:])
        readings = list(reader)
        assert [r.inches for r in readings] == RECORDED_INCHES
        assert {r.sonar for r in readings} == {"pan"}
        assert readings[-1].t_s == 5.0
        assert list(reader) == []


def test_a_reader_at_another_baud_rate_stamps_by_its_byte_time():
    with EZ4Reader("loop://", baud=19200, clock=Clock(1.0)) as reader:
        assert reader.port.baudrate == 19200
        reader.port.write(b"R010\rR011\r")
        assert [r.t_s for r in reader.poll()] == [1.0 - 5 * 10 / 19200, 1.0]


@pytest.mark.parametrize("url", ["/nonexistent/ttyUSB9", "bogus://x"])
def test_a_port_that_cannot_be_opened_is_a_port_error_naming_it(url):
    with pytest.raises(ez4.PortError, match="cannot open") as info:
        EZ4Reader(url)
    assert url in str(info.value) and isinstance(info.value, ValueError)


# ------------------------------------------------------------------------ the companion

mavlink_link = pytest.importorskip("sonarnav.mavlink.link")


class Readings:
    """A serial sonar that hands out what the test gives it."""

    def __init__(self):
        self.queue = []

    def poll(self):
        out, self.queue = self.queue, []
        return out


def companion_with(source, monkeypatch, config=None):
    """A companion whose forward sonar is ``source``, taken off at t = 0, and the list
    the measurements handed to its stack go into."""
    from sonarnav.mavlink import wire
    from sonarnav.mavlink.companion import Companion
    from sonarnav.planning import make_planner
    from sonarnav.types import VehicleState
    config = config or Config()
    here, there = mavlink_link.memory_pair(mavlink_link.COMPANION_ID,
                                           mavlink_link.VEHICLE_ID)
    companion = Companion(here, make_planner("vfh", config), config, (12, 9),
                          (0, 0, 14, 11), serial_sonars={"forward": source})
    handed = []
    original = companion.autopilot.on_measurements

    def spy(measurements, t_s):
        handed.append(list(measurements))
        return original(measurements, t_s)

    monkeypatch.setattr(companion.autopilot, "on_measurements", spy)
    there.mav.send(there.mav.heartbeat_encode(2, 12, 0, 0, 4))
    for msg in wire.pose_messages(there.mav, 0.0, VehicleState(1.0, 1.0, 0.0)):
        there.mav.send(msg)
    companion.poll()
    assert companion.started
    return companion, there, handed


def test_the_forward_sonar_comes_from_serial_and_its_distance_sensor_is_ignored(
        monkeypatch):
    from sonarnav.mavlink import wire
    from sonarnav.types import VehicleState
    source = Readings()
    companion, there, handed = companion_with(source, monkeypatch)
    sonar = companion.config.sonar
    for msg in wire.pose_messages(there.mav, 1.0, VehicleState(1.0, 1.0, 0.0)):
        there.mav.send(msg)
    companion.poll()
    wall = companion.now_wall                     # when vehicle time 1000 ms was heard
    source.queue = [EZ4Reading(wall + 0.0123, "forward", 100, inches_to_m(100)),
                    EZ4Reading(wall + 0.0123, "forward", 254, inches_to_m(254)),
                    EZ4Reading(wall + 0.005, "forward", 6, inches_to_m(6)),  # clock went back
                    EZ4Reading(wall + 0.030, "forward", 250, inches_to_m(250))]
    companion.poll_sonars()
    there.mav.send(wire.distance_sensor(there.mav, 1.04, "forward", 0.0, 1.0, sonar))
    there.mav.send(wire.distance_sensor(there.mav, 1.04, "pan", 0.5, 2.032, sonar))
    companion.poll()
    companion._flush()
    got = [(m.t_s, m.sonar, m.bearing, m.range_m) for batch in handed for m in batch]
    forward = [g for g in got if g[1] == "forward"]
    # stamped 12.3 ms after vehicle time 1.0 s; the one whose clock went back keeps the
    # time before it; 250 in is beyond the configured 240 in: no echo within range
    assert [(t, bearing) for t, _, bearing, _ in forward] == \
        [(1.012, 0.0), (1.012, 0.0), (1.012, 0.0), (1.03, 0.0)]
    ranges = [r for *_, r in forward]
    assert ranges[0] == 2.54 and ranges[2] == sonar.min_range_m
    assert math.isnan(ranges[1]) and math.isnan(ranges[3])
    pan = [g for g in got if g[1] == "pan"]
    assert len(pan) == 1 and pan[0][0] == 1.04 and pan[0][3] == pytest.approx(2.032)
    assert len(forward) == 4                                      # none from MAVLink
    assert [len(batch) for batch in handed] == [3, 1, 1]    # one batch per time
    assert companion.counts["replaced_by_serial"] == 1
    assert companion.summary()["ignored"]["replaced_by_serial"] == 1


def test_serial_readings_before_the_take_off_are_dropped_and_counted(monkeypatch):
    from sonarnav.mavlink.companion import Companion
    from sonarnav.planning import make_planner
    config = Config()
    here, _ = mavlink_link.memory_pair(mavlink_link.COMPANION_ID, mavlink_link.VEHICLE_ID)
    with EZ4Reader("loop://") as reader:
        companion = Companion(here, make_planner("vfh", config), config, (12, 9),
                              (0, 0, 14, 11), serial_sonars={"forward": reader})
        reader.port.write(b"R100\rR101\rR10")
        assert companion.run(connect_timeout_s=0.2) == 1         # nobody on the link
        assert companion.counts["serial_before_takeoff"] == 2
        assert companion.summary()["serial_sonars"]["forward"]["readings"] == 2


def test_a_silent_serial_sonar_makes_the_watchdog_hover(monkeypatch):
    from sonarnav.mavlink import wire
    from sonarnav.types import VehicleState
    source = Readings()
    companion, there, _ = companion_with(source, monkeypatch)
    sonar = companion.config.sonar
    for msg in wire.pose_messages(there.mav, 0.6, VehicleState(1.0, 1.0, 0.0)):
        there.mav.send(msg)
    there.mav.send(wire.distance_sensor(there.mav, 0.6, "pan", 0.5, 2.032, sonar))
    companion.poll()
    companion.decide_if_due(600_000_000)
    assert companion.stale and companion.decisions == 0
    assert "watchdog: stale serial forward sonar data, hovering" in companion.told
    source.queue = [EZ4Reading(companion.now_wall, "forward", 100, 2.54)]
    companion.poll_sonars()
    companion.decide_if_due(800_000_000)
    assert not companion.stale and companion.decisions == 1


def test_the_companion_refuses_a_serial_pan_sonar_without_its_servo_and_lockstep():
    from sonarnav.mavlink.companion import Companion
    from sonarnav.mavlink.pan import PanServo
    from sonarnav.planning import make_planner
    config = Config()
    here, _ = mavlink_link.memory_pair(mavlink_link.COMPANION_ID, mavlink_link.VEHICLE_ID)
    planner = make_planner("vfh", config)
    with pytest.raises(ValueError, match="only be forward, pan"):
        Companion(here, planner, config, (12, 9), (0, 0, 14, 11),
                  serial_sonars={"down": Readings()})
    with pytest.raises(ValueError, match="needs the servo that pans it"):
        Companion(here, planner, config, (12, 9), (0, 0, 14, 11),
                  serial_sonars={"pan": Readings()})
    with pytest.raises(ValueError, match="needs the servo that pans it"):
        Companion(here, planner, config, (12, 9), (0, 0, 14, 11),
                  serial_sonars={"forward": Readings()}, pan_servo=PanServo(9))
    with pytest.raises(ValueError, match="lockstep"):
        Companion(here, planner, config, (12, 9), (0, 0, 14, 11), lockstep=True,
                  serial_sonars={"forward": Readings()})


def test_a_serial_range_is_the_range_the_same_reading_gives_over_mavlink():
    from sonarnav.mavlink import wire
    mav, parser = mavlink_link.mavlink.MAVLink(None), mavlink_link.mavlink.MAVLink(None)
    config = SonarConfig()
    for inches in range(6, 256):
        r = stack_range(inches_to_m(inches), config)
        msg = parser.parse_buffer(wire.distance_sensor(mav, 0.0, "forward", 0.0, r,
                                                       config).pack(mav))[0]
        over = wire.measurement(msg, config).range_m
        assert over == r or (math.isnan(over) and math.isnan(r)), inches


# ------------------------------------------------------------------------ the options

COMPANION = ["companion", "--connect", "udpout:127.0.0.1:9", "--goal", "12", "9",
             "--bounds", "0", "0", "14", "11"]


@pytest.mark.parametrize("extra, option, says", [
    (["--sonar-serial", "pan=/dev/ttyUSB1"], "--sonar-serial", "give --pan-servo N"),
    (["--sonar-serial", "forward=loop://", "pan=loop://"], "--sonar-serial",
     "give --pan-servo N"),
    (["--pan-servo", "9"], "--pan-servo", "give --sonar-serial pan=DEVICE"),
    (["--pan-lag", "0.1"], "--pan-lag", "give --sonar-serial pan=DEVICE"),
    (["--sonar-serial", "pan=loop://", "--pan-servo", "0"], "--pan-servo", "1 … 32"),
    (["--sonar-serial", "pan=loop://", "--pan-actuator", "7"], "--pan-actuator",
     "1 … 6"),
    (["--sonar-serial", "pan=loop://", "--pan-servo", "9", "--pan-pwm", "1500", "1500"],
     "--pan-pwm", "must differ"),
    (["--sonar-serial", "pan=loop://", "--pan-servo", "9", "--pan-pwm", "100", "2000"],
     "--pan-pwm", "500 … 2500"),
    (["--sonar-serial", "pan=loop://", "--pan-actuator", "1", "--pan-pwm", "1000",
      "2000"], "--pan-pwm", "--pan-actuator sends -1 … 1"),
    (["--sonar-serial", "pan=loop://", "--pan-servo", "9", "--pan-lag", "-1"],
     "--pan-lag", "0 … 1 s"),
    (["--sonar-serial", "forward"], "--sonar-serial", "expected SONAR=DEVICE"),
    (["--sonar-serial", "forward="], "--sonar-serial", "expected SONAR=DEVICE"),
    (["--sonar-serial", "=/dev/ttyUSB0"], "--sonar-serial", "expected SONAR=DEVICE"),
    (["--sonar-serial", "left=/dev/ttyUSB0"], "--sonar-serial", "no sonar 'left'"),
    (["--sonar-serial", "forward=loop://", "forward=loop://"], "--sonar-serial",
     "given twice"),
    (["--sonar-serial", "forward=loop://", "--lockstep"], "--sonar-serial",
     "not with --lockstep"),
    (["--sonar-serial", "forward=loop://", "--sonar-baud", "0"], "--sonar-baud",
     "> 0"),
    (["--sonar-baud", "9600"], "--sonar-baud", "give --sonar-serial"),
    (["--sonar-serial", "forward=/nonexistent/ttyUSB9"], "--sonar-serial",
     "cannot open"),
    (["--sonar-serial", "forward=bogus://x"], "--sonar-serial", "cannot open"),
])
def test_bad_serial_sonar_options_are_one_line_naming_the_option(extra, option, says,
                                                                 capsys, monkeypatch):
    from sonarnav.cli import main

    def no_link(*args, **kwargs):
        raise AssertionError("connected before the options were checked")

    monkeypatch.setattr(mavlink_link, "connect", no_link)
    assert main([*COMPANION, *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"sonarnav: error: {option}"), err
    assert says in err, err
    if says in ("expected SONAR=DEVICE", "no sonar 'left'", "given twice"):
        assert "accepted: forward=DEVICE pan=DEVICE" in err, err


def test_a_bad_baud_rate_word_is_argparse_s_one_line(capsys):
    from sonarnav.cli import main
    assert main([*COMPANION, "--sonar-serial", "forward=loop://",
                 "--sonar-baud", "fast"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--sonar-baud" in err, err


@pytest.mark.parametrize("baud", [None, 19200])
def test_the_serial_sonar_reaches_the_companion_and_is_closed_after(baud, monkeypatch,
                                                                     capsys):
    from sonarnav.cli import main
    from sonarnav.mavlink.companion import Companion
    seen = []

    def run(self, connect_timeout_s=30.0):
        seen.append({name: (reader.url, reader.port.baudrate, reader.port)
                     for name, reader in self.serial_sonars.items()})
        return 1

    monkeypatch.setattr(Companion, "warm_up", lambda self: 0.0)
    monkeypatch.setattr(Companion, "run", run)
    extra = [] if baud is None else ["--sonar-baud", str(baud)]
    assert main([*COMPANION, "--sonar-serial", "forward=loop://", *extra]) == 1
    [(url, rate, port)] = seen[0].values()
    assert list(seen[0]) == ["forward"] and url == "loop://"
    assert rate == (baud or 9600) and not port.is_open
    assert "forward sonar on serial loop://" in capsys.readouterr().err


# ------------------------------------------------------------------------ the pan servo

def test_a_serial_pan_sonar_sweeps_its_servo_and_reads_at_the_angle_sent_before(
        monkeypatch):
    """The companion sends DO_SET_SERVO every sonar period along the sweep of the
    simulated servo, and a serial pan reading gets the angle of the newest command sent
    at least the lag before it; one before any such command is dropped and counted."""
    from sonarnav.mavlink import wire
    from sonarnav.mavlink.companion import Companion
    from sonarnav.mavlink.pan import PanServo
    from sonarnav.planning import make_planner
    from sonarnav.sensing.array import pan_angle
    from sonarnav.types import VehicleState
    config = Config()
    here, there = mavlink_link.memory_pair(mavlink_link.COMPANION_ID,
                                           mavlink_link.VEHICLE_ID)
    source = Readings()
    servo = PanServo(9, pwm_right_us=1100, pwm_left_us=1900, lag_s=0.02)
    companion = Companion(here, make_planner("vfh", config), config, (12, 9),
                          (0, 0, 14, 11), serial_sonars={"pan": source}, pan_servo=servo)
    handed = []
    original = companion.autopilot.on_measurements
    monkeypatch.setattr(companion.autopilot, "on_measurements",
                        lambda ms, t: handed.append(list(ms)) or original(ms, t))
    clock = [100.0]
    monkeypatch.setattr("sonarnav.mavlink.companion.time.monotonic", lambda: clock[0])
    there.mav.send(there.mav.heartbeat_encode(2, 12, 0, 0, 4))
    for t_s in (0.0, 1.0):                        # the take-off, then vehicle time 1 s
        for msg in wire.pose_messages(there.mav, t_s, VehicleState(1.0, 1.0, 0.0)):
            there.mav.send(msg)
        companion.poll()
    while there.recv(0.0) is not None:            # what the take-off sent
        pass
    sent = []
    for _ in range(4):                     # vehicle times 1.000, 1.030, 1.060, 1.090 s
        companion.poll_sonars()
        while (msg := there.recv(0.0)) is not None:
            if msg.get_type() == "COMMAND_LONG":
                sent.append((round(companion.now_ms + (clock[0] - companion.now_wall)
                                   * 1000), msg.command, msg.param1, msg.param2))
        clock[0] += 0.03
    # due at 1000 ms, then every 50 ms of the vehicle's clock: 1000 and 1060 (1050 due)
    limit = math.radians(config.sonar.pan_limit_deg)
    pwm = [round(1500 + 400 * pan_angle(t / 1000, config.sonar) / limit)
           for t in (1000, 1060)]
    assert sent == [(1000, 183, 9.0, pwm[0]), (1060, 183, 9.0, pwm[1])]
    assert companion.summary()["pan_commands"] == 2
    wall = companion.now_wall
    source.queue = [EZ4Reading(wall + 0.010, "pan", 100, 2.54),    # 1010 ms: none 20 ms before
                    EZ4Reading(wall + 0.025, "pan", 101, 2.5654),  # 1025 ms: the first
                    EZ4Reading(wall + 0.085, "pan", 102, 2.5908)]  # 1085 ms: the second
    companion.poll_sonars()
    companion._flush()
    got = [(m.t_s, m.sonar, m.bearing) for batch in handed for m in batch]
    angles = [(p - 1500) / 400 * limit for p in pwm]
    assert got == [(1.025, "pan", angles[0]), (1.085, "pan", angles[1])]
    assert companion.counts["pan_angle_unknown"] == 1


def test_a_pan_actuator_sends_do_set_actuator_with_the_others_unchanged():
    from sonarnav.mavlink.pan import PanServo
    mav, parser = mavlink_link.mavlink.MAVLink(None), mavlink_link.mavlink.MAVLink(None)
    servo = PanServo(3, "actuator")
    msg = parser.parse_buffer(servo.message(mav, (1, 1), -0.5).pack(mav))[0]
    params = [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6]
    assert msg.command == 187 and params[2] == -0.5 and msg.param7 == 0
    assert all(math.isnan(p) for i, p in enumerate(params) if i != 2)


@pytest.mark.parametrize("command, angle_deg, value", [
    ("servo", -90.0, 1000.0), ("servo", 90.0, 2000.0), ("servo", 0.0, 1500.0),
    ("servo", 45.0, 1750.0), ("servo", 100.0, 2000.0),    # clamped to the sweep's end
    ("servo", 0.1, 1501.0),                               # whole µs: 1500.56 → 1501
    ("actuator", -90.0, -1.0), ("actuator", 45.0, 0.5)])
def test_a_pan_command_is_linear_in_the_angle_between_the_sweep_s_ends(command, angle_deg,
                                                                       value):
    from sonarnav.mavlink.pan import PanServo
    servo, limit = PanServo(1, command), math.radians(90.0)
    assert servo.value(math.radians(angle_deg), limit) == value
    back = servo.angle(value, limit)
    assert abs(back - math.radians(max(-90.0, min(90.0, angle_deg)))) <= (
        0.5 / 500 * limit if command == "servo" else 1e-12)


def test_reversed_pulse_widths_sweep_the_other_way():
    from sonarnav.mavlink.pan import PanServo
    servo, limit = PanServo(1, pwm_right_us=2000, pwm_left_us=1000), math.radians(90.0)
    assert servo.value(-limit, limit) == 2000.0 and servo.value(limit, limit) == 1000.0
    assert servo.angle(1250.0, limit) == pytest.approx(0.5 * limit)


def test_the_pan_servo_options_reach_the_companion(monkeypatch, capsys):
    from sonarnav.cli import main
    from sonarnav.mavlink.companion import Companion
    from sonarnav.mavlink.pan import PanServo
    seen = []

    def run(self, connect_timeout_s=30.0):
        seen.append((sorted(self.serial_sonars), self.pan_servo))
        return 1

    monkeypatch.setattr(Companion, "warm_up", lambda self: 0.0)
    monkeypatch.setattr(Companion, "run", run)
    assert main([*COMPANION, "--sonar-serial", "pan=loop://", "--pan-actuator", "2",
                 "--pan-lag", "0.05"]) == 1
    assert main([*COMPANION, "--sonar-serial", "pan=loop://", "forward=loop://",
                 "--pan-servo", "10", "--pan-pwm", "1900", "1100"]) == 1
    assert seen == [(["pan"], PanServo(2, "actuator", lag_s=0.05)),
                    (["forward", "pan"], PanServo(10, "servo", 1900, 1100, 0.02))]
    assert "sweeping the pan servo on servo output 10" in capsys.readouterr().err
