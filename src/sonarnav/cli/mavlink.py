"""Sub-commands that speak MAVLink (``docs/tools/mavlink.md``): ``sim --mavlink``, the
simulator as a MAVLink vehicle, and ``companion``, the on-board stack on a companion
computer beside a flight controller. Both need the ``mavlink`` extra (pymavlink),
imported only when one of them runs."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from sonarnav.cli.common import (
    CliError,
    add_config_options,
    add_task_options,
    config_from_args,
    seed_value,
    start_goal,
)
from sonarnav.cli.paths import output_file
from sonarnav.mavlink import ez4
from sonarnav.mavlink.pan import PanServo, PanServoError
from sonarnav.planning import make_planner
from sonarnav.recording.mcap_recorder import McapRecorder, require_mcap
from sonarnav.world import load_world

URLS = ("URL as pymavlink and MAVProxy spell it: udpin:HOST:PORT, udpout:HOST:PORT, "
        "tcp:HOST:PORT, tcpin:HOST:PORT or a serial device (with --baud)")
KEY_HELP = ("MAVLink 2 signing: a file of exactly 32 bytes, the secret key both ends "
            "share (head -c 32 /dev/urandom > FILE); messages are signed, and unsigned or "
            "wrongly signed ones refused and counted")


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``sim`` and ``companion`` on the ``sonarnav`` sub-parsers ``sub``."""
    sim = sub.add_parser("sim", help="the simulator as a MAVLink vehicle",
                         description="Run the simulator's physics and sensors as a MAVLink "
                                     "vehicle that a companion (`sonarnav companion`) or a "
                                     "ground station flies with setpoints; only sensor data "
                                     "crosses the link.")
    sim.add_argument("--mavlink", required=True, metavar="URL", help=f"the link: {URLS}")
    sim.add_argument("--world", default="fig3-1", help="world name or map file")
    add_task_options(sim)
    sim.add_argument("--lockstep", action="store_true",
                     help="advance simulated time only when the companion has answered each "
                          "tick's TIMESYNC (deterministic); default: real time")
    sim.add_argument("--pose-rate", type=float, default=50.0, metavar="HZ",
                     help="real time: the rate of the pose or odometry messages (Hz, "
                          "default 50; lockstep sends every physics tick's)")
    sim.add_argument("--planner-free", action="store_true",
                     help="end only on a collision or the time limit (no goal or progress "
                          "conditions): for a vehicle flown by hand or by another mission")
    sim.add_argument("--baud", type=int, default=57600, help="serial baud rate (57600)")
    sim.add_argument("--wait", type=float, default=60.0, metavar="S",
                     help="how long to wait for the companion's HEARTBEAT (s, default 60)")
    sim.add_argument("--link-timeout", type=float, default=10.0, metavar="S",
                     help="lockstep: give up after S s without an answer (default 10)")
    sim.add_argument("--key", metavar="FILE", help=KEY_HELP)
    sim.add_argument("--json", action="store_true",
                     help="print what `sonarnav fly --json` prints, as one JSON object")
    add_config_options(sim)
    sim.set_defaults(func=cmd_sim)

    companion = sub.add_parser(
        "companion", help="fly a MAVLink vehicle with the on-board stack",
        description="The on-board stack (sensor monitor, localisation, certainty grid, "
                    "planner) on a companion computer: reads the vehicle's pose and "
                    "DISTANCE_SENSOR sonars, streams SET_POSITION_TARGET_LOCAL_NED velocity "
                    "and yaw setpoints. Never arms unless --arm is given.")
    companion.add_argument("--connect", required=True, metavar="URL", help=f"the link: {URLS}")
    companion.add_argument("--planner", default="vfh-star", help="a planner of `sonarnav "
                           "planners` (default vfh-star)")
    companion.add_argument("--goal", nargs=2, type=float, required=True, metavar=("X", "Y"),
                           help="goal in the local frame (m, ENU: x east, y north)")
    companion.add_argument("--bounds", nargs=4, type=float, required=True,
                           metavar=("XMIN", "YMIN", "XMAX", "YMAX"),
                           help="the area flown in (m, ENU): what the map covers")
    companion.add_argument("--seed", type=seed_value, default=0,
                           help="seed of the planner's and estimator's random streams")
    companion.add_argument("--lockstep", action="store_true",
                           help="decide on the vehicle's per-tick TIMESYNC (with `sonarnav "
                                "sim --lockstep`)")
    companion.add_argument("--arm", action="store_true",
                           help="send an arm command once connected (never otherwise)")
    companion.add_argument("--max-age", type=float, default=0.5, metavar="S",
                           help="hover when pose or sonar data is older than S s (0.5)")
    companion.add_argument("--link-timeout", type=float, default=3.0, metavar="S",
                           help="stop streaming when the vehicle is silent for S s (3)")
    companion.add_argument("--fence-margin", type=float, default=0.0, metavar="M",
                           help="geofence: keep the vehicle's disc M m inside --bounds, "
                                "slowing to stop at the fence and hovering beyond it (0)")
    companion.add_argument("--record", metavar="FILE.mcap",
                           help="write the flight as an MCAP recording (the vehicle's time) "
                                "to open in Foxglove, as `fly --record` does, less the "
                                "truth topics (needs sonarnav[record])")
    companion.add_argument("--baud", type=int, default=57600, help="serial baud rate")
    companion.add_argument("--key", metavar="FILE", help=KEY_HELP)
    companion.add_argument("--sonar-serial", nargs="+", metavar="SONAR=DEVICE",
                           help="read the sonar's LV-MaxSonar-EZ4 serial output (TX pin 5, "
                                "RS232 levels: a TTL UART needs an inverter) instead of "
                                "its DISTANCE_SENSOR: forward=DEVICE and/or pan=DEVICE, "
                                "a device such as /dev/ttyUSB0 or a pyserial URL (pan "
                                "needs --pan-servo or --pan-actuator: the companion "
                                "sweeps the servo); real time only, not with --lockstep")
    companion.add_argument("--sonar-baud", type=int, metavar="BAUD",
                           help=f"baud rate of --sonar-serial (default {ez4.BAUD}, the "
                                "EZ4's, 8N1)")
    pan = companion.add_mutually_exclusive_group()
    pan.add_argument("--pan-servo", type=int, metavar="N",
                     help="--sonar-serial pan: sweep the pan servo on the autopilot's "
                          "servo output N with MAV_CMD_DO_SET_SERVO (ArduPilot; "
                          "SERVOn_FUNCTION = 0)")
    pan.add_argument("--pan-actuator", type=int, metavar="N",
                     help="--sonar-serial pan: sweep it with MAV_CMD_DO_SET_ACTUATOR on "
                          "the output of function 'Peripheral via Actuator Set N' (PX4; "
                          "N = 1 … 6)")
    companion.add_argument("--pan-pwm", type=int, nargs=2, metavar=("RIGHT", "LEFT"),
                           help="--pan-servo: pulse widths (µs) at the right and left "
                                "ends of the sweep (1000 2000)")
    companion.add_argument("--pan-lag", type=float, metavar="S",
                           help="--sonar-serial pan: a reading points where the servo "
                                "was sent S s before it (0.02; measure it on the vehicle)")
    companion.add_argument("--json", action="store_true",
                           help="print a JSON summary at the end")
    add_config_options(companion)
    companion.set_defaults(func=cmd_companion)


def _positive(value: float, option: str) -> float:
    if not value > 0:
        raise CliError(f"{option} must be > 0, got {value}")
    return value


def _note(line: str) -> None:
    print(f"sonarnav: {line}", file=sys.stderr, flush=True)


def _key(args: argparse.Namespace) -> bytes | None:
    """The signing key of ``--key``, if given; a one-line error if it is unusable."""
    if args.key is None:
        return None
    from sonarnav.mavlink.link import KeyFileError, load_key
    try:
        return load_key(args.key)
    except KeyFileError as exc:
        raise CliError(f"--key: {exc}") from None


def _serial_sonars(args: argparse.Namespace) -> tuple[dict[str, str], int]:
    """The sonars of ``--sonar-serial`` (name → device) and ``--sonar-baud``; a
    one-line error naming the option for a value it does not accept."""
    baud = args.sonar_baud
    if not args.sonar_serial:
        if baud is not None:
            raise CliError("--sonar-baud is the baud rate of --sonar-serial: give "
                           "--sonar-serial forward=DEVICE too")
        return {}, ez4.BAUD
    accepted = " ".join(f"{name}=DEVICE" for name in ez4.SERIAL_SONARS)
    sonars: dict[str, str] = {}
    for item in args.sonar_serial:
        name, equals, device = item.partition("=")
        if not (equals and name and device):
            raise CliError(f"--sonar-serial {item}: expected SONAR=DEVICE, accepted: "
                           f"{accepted} (e.g. forward=/dev/ttyUSB0)")
        if name not in ez4.SERIAL_SONARS:
            raise CliError(f"--sonar-serial {item}: no sonar {name!r}; accepted: "
                           f"{accepted}")
        if name in sonars:
            raise CliError(f"--sonar-serial: {name} given twice ({name}={sonars[name]} "
                           f"and {item}); accepted: {accepted}, once")
        sonars[name] = device
    if args.lockstep:
        raise CliError("--sonar-serial reads a sonar in real time: not with --lockstep")
    if baud is not None and not baud > 0:
        raise CliError(f"--sonar-baud must be a baud rate > 0 (the EZ4's is {ez4.BAUD}), "
                       f"got {baud}")
    return sonars, ez4.BAUD if baud is None else baud


def _pan_servo(args: argparse.Namespace, sonars: dict[str, str]):
    """The ``PanServo`` of ``--pan-servo``/``--pan-actuator``, ``--pan-pwm`` and
    ``--pan-lag`` for a serial panning sonar, else None; a one-line error naming the
    option for a bad or missing one."""
    output = args.pan_servo if args.pan_servo is not None else args.pan_actuator
    option = "--pan-servo" if args.pan_servo is not None else "--pan-actuator"
    if "pan" not in sonars:
        for given, name in ((output, option), (args.pan_pwm, "--pan-pwm"),
                            (args.pan_lag, "--pan-lag")):
            if given is not None:
                raise CliError(f"{name} drives the servo of a panning sonar read over "
                               "serial: give --sonar-serial pan=DEVICE too")
        return None
    if output is None:
        raise CliError(f"--sonar-serial pan={sonars['pan']}: the EZ4's output has no beam "
                       "angle, so the companion sweeps the servo: give --pan-servo N "
                       "(ArduPilot servo output) or --pan-actuator N (PX4 actuator set)")
    if args.pan_pwm is not None and args.pan_actuator is not None:
        raise CliError("--pan-pwm is the pulse width of --pan-servo: --pan-actuator "
                       "sends -1 … 1")
    given = {} if args.pan_pwm is None else dict(zip(("pwm_right_us", "pwm_left_us"),
                                                     args.pan_pwm, strict=True))
    if args.pan_lag is not None:
        given["lag_s"] = args.pan_lag
    try:          # what is not given takes PanServo's defaults
        return PanServo(output, "servo" if args.pan_servo is not None else "actuator",
                        **given)
    except PanServoError as exc:
        bad = {"lag_s": "--pan-lag", "pwm_right_us": "--pan-pwm",
               "pwm_left_us": "--pan-pwm"}.get(exc.field, option)
        raise CliError(f"{bad}: {exc}") from None


def _open_sonars(sonars: dict[str, str], baud: int) -> dict[str, ez4.EZ4Reader]:
    """An open ``EZ4Reader`` per sonar of ``--sonar-serial``; a one-line error naming
    the option for one that cannot be opened (none left open)."""
    readers: dict[str, ez4.EZ4Reader] = {}
    try:
        for name, device in sonars.items():
            try:
                readers[name] = ez4.EZ4Reader(device, sonar=name, baud=baud)
            except ez4.PortError as exc:
                raise CliError(f"--sonar-serial {name}={device}: {exc}") from None
            except ImportError:
                raise CliError("--sonar-serial needs pyserial, in the optional MAVLink "
                               "extra: pip install 'sonarnav[mavlink]'") from None
    except CliError:
        for reader in readers.values():
            reader.close()
        raise
    return readers


def cmd_sim(args: argparse.Namespace) -> int:
    for option in ("wait", "link_timeout", "pose_rate"):
        _positive(getattr(args, option), f"--{option.replace('_', '-')}")
    config = config_from_args(args)
    world = load_world(args.world)
    start, goal = start_goal(args, world)
    try:   # lazy: pymavlink is an optional extra
        from sonarnav.mavlink.link import VEHICLE_ID, connect
        from sonarnav.mavlink.vehicle import LinkLost, MavlinkVehicle
    except ImportError:
        raise CliError("sim --mavlink needs the optional MAVLink extra: pip install "
                       "'sonarnav[mavlink]'") from None
    key = _key(args)
    link = connect(args.mavlink, VEHICLE_ID, args.baud)
    try:
        if key is not None:
            link.sign(key)
        vehicle = MavlinkVehicle(world, config, link, lockstep=args.lockstep,
                                 planner_free=args.planner_free,
                                 link_timeout_s=args.link_timeout,
                                 pose_rate_hz=args.pose_rate)
        vehicle.warm_up()
        x0, y0, x1, y1 = world.bounds
        _note(f"vehicle on {args.mavlink}, world {world.name}: fly it with `sonarnav "
              f"companion --connect URL --goal {goal[0]:g} {goal[1]:g} --bounds {x0:g} "
              f"{y0:g} {x1:g} {y1:g} --seed {args.seed}"
              f"{' --lockstep' if args.lockstep else ''}`")
        try:
            vehicle.wait_for_companion(args.wait)
            episode = vehicle.fly(np.random.default_rng(args.seed), start, goal)
        except LinkLost as exc:
            raise CliError(str(exc)) from None
    finally:
        link.close()
    result = {
        "world": world.name, "planner": None, "seed": args.seed,
        "outcome": episode.outcome, "reached": episode.reached,
        "collided": episode.collided, "time_s": round(episode.time_s, 3),
        "path_length_m": round(episode.path_length_m, 3),
        "steps": vehicle.counts["setpoints"],
        "min_clearance_m": round(episode.min_clearance_m, 3),
        "pose_error": None, "figures": [],
        "mavlink": {"lockstep": args.lockstep, "signed": link.signed, "sent": link.sent,
                    "received": link.received, "bad_data": link.bad_data,
                    "refused": link.refused, **dict(sorted(vehicle.counts.items()))},
    }
    if not args.lockstep:
        result["mavlink"]["realtime"] = vehicle.realtime_summary()
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{world.name} · over MAVLink · seed {args.seed}: {episode.outcome} after "
              f"{episode.time_s:.1f} s, path {episode.path_length_m:.1f} m, "
              f"{result['steps']} setpoints")
    return 0


def cmd_companion(args: argparse.Namespace) -> int:
    for option in ("max_age", "link_timeout"):
        _positive(getattr(args, option), f"--{option.replace('_', '-')}")
    x0, y0, x1, y1 = args.bounds
    if not (x0 < x1 and y0 < y1):
        raise CliError(f"--bounds {x0:g} {y0:g} {x1:g} {y1:g}: need XMIN < XMAX and "
                       "YMIN < YMAX")
    if not args.fence_margin >= 0:
        raise CliError(f"--fence-margin must be a distance >= 0 m, got {args.fence_margin:g}")
    sonars, sonar_baud = _serial_sonars(args)
    pan_servo = _pan_servo(args, sonars)
    if args.record is not None:
        output_file(args.record, "--record", (".mcap",))
        require_mcap("--record")
    config = config_from_args(args)
    planner = make_planner(args.planner, config)
    try:   # lazy: pymavlink is an optional extra
        from sonarnav.mavlink.companion import Companion, geofence
        from sonarnav.mavlink.link import COMPANION_ID, connect
    except ImportError:
        raise CliError("companion needs the optional MAVLink extra: pip install "
                       "'sonarnav[mavlink]'") from None
    try:
        geofence(args.bounds, config.vehicle.radius_m + args.fence_margin)
    except ValueError:
        raise CliError(f"--bounds {x0:g} {y0:g} {x1:g} {y1:g}: no room inside the geofence "
                       f"(the vehicle's disc and --fence-margin {args.fence_margin:g} m "
                       "from each side)") from None
    key = _key(args)
    readers = _open_sonars(sonars, sonar_baud)
    try:
        link = connect(args.connect, COMPANION_ID, args.baud)
        try:
            if key is not None:
                link.sign(key)
            recorder = None if args.record is None else McapRecorder(
                args.record, None, tuple(args.goal), config,
                metadata={"planner": planner.name, "seed": str(args.seed),
                          "source": f"sonarnav companion --connect {args.connect}"})
            companion = Companion(link, planner, config, tuple(args.goal),
                                  tuple(args.bounds), seed=args.seed,
                                  lockstep=args.lockstep, arm=args.arm,
                                  max_age_s=args.max_age, link_timeout_s=args.link_timeout,
                                  fence_margin_m=args.fence_margin,
                                  serial_sonars=readers, pan_servo=pan_servo,
                                  recorder=recorder, say=_note)
            companion.warm_up()
            if key is None:
                _note("warning: the link is not authenticated (no --key, no MAVLink 2 "
                      "signing): anyone on it can send the vehicle setpoints")
            for name, reader in readers.items():
                _note(f"{name} sonar on serial {reader.url} at {reader.baud} baud (its "
                      "DISTANCE_SENSOR ignored)")
            if pan_servo is not None:
                _note(f"sweeping the pan servo on {pan_servo.command} output "
                      f"{pan_servo.output}")
            try:
                status = companion.run()
            finally:   # a recording is closed, and so readable, however the run ends
                if recorder is not None:
                    recorder.close(companion.outcome)
                    _note(f"wrote {args.record} ({companion.outcome})")
        finally:
            link.close()
    finally:
        for reader in readers.values():
            reader.close()
    if args.json:
        print(json.dumps({"planner": planner.name, "seed": args.seed,
                          "exit": "ended" if status == 0 else "link-lost",
                          **companion.summary()}))
    return status
