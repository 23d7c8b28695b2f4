"""``wigwag node <stage>`` and ``wigwag launch``: the split pipeline from the command line.

Thin, as the rest of the CLI: each command builds its options (see :mod:`wigwag.ros.nodes`),
calls the node function and exits with its code; a WigwagError (a bad option, a missing
file, an unknown gesture set) is a message on stderr and exit code 2.

- ``node_app``: ``estimator``, ``recognizer``, ``controller``, ``guard``; mounted as
  ``wigwag node``.
- :func:`launch`: the four as child processes for one source (``wigwag launch``);
  ``--dry-run`` prints the four equivalent commands instead.

Until they are mounted, ``python -m wigwag.ros.cli_nodes <stage|launch> ...`` runs the
same commands.
"""

from __future__ import annotations

import logging
import shlex
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from wigwag.errors import WigwagError
from wigwag.sources.base import parse_image_size

__all__ = ["controller", "estimator", "guard", "launch", "main", "node_app", "recognizer", "standalone_app"]

errors = Console(stderr=True)

node_app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Run one pipeline stage as a ROS 2 node over DDS (no ROS install needed).",
)

#: ``node_app``'s commands plus ``launch``, for ``python -m wigwag.ros.cli_nodes``.
standalone_app = typer.Typer(
    add_completion=False, no_args_is_help=True, help="wigwag's split pipeline: ROS 2 nodes over DDS."
)

Namespace = Annotated[str, typer.Option(help="ROS namespace of the pipeline's topics.")]
DomainId = Annotated[int | None, typer.Option(help="DDS domain (default: ROS_DOMAIN_ID, else 0).")]
Discovery = Annotated[
    str | None,
    typer.Option(
        help="DDS discovery: localhost, subnet, off or system_default "
        "(default: ROS_AUTOMATIC_DISCOVERY_RANGE; ROS_LOCALHOST_ONLY=1 overrides)."
    ),
]
StaticPeers = Annotated[
    list[str] | None,
    typer.Option(help="Also discover nodes at this address (default: ROS_STATIC_PEERS); repeatable."),
]
Reliable = Annotated[
    bool,
    typer.Option("--reliable", help="Lossless skeletons and events (reliable, keep last 1000); both ends."),
]
Gestures = Annotated[str, typer.Option(help="Arm gesture set: a shipped name or a YAML path.")]
Hands = Annotated[
    str | None, typer.Option(help="Hand gestures instead: a finger-code table (seed002) or a model (.npz).")
]
Teleop = Annotated[
    str | None, typer.Option(help="Teleop profile: name or path (default: the gesture set's own).")
]
Dynamic = Annotated[
    str | None, typer.Option(help="With --hands: a spotting detector (.npz) for dynamic gestures.")
]
Labeller = Annotated[
    str | None, typer.Option(help="With --dynamic: a model naming whole performances (.npz).")
]
StillLabels = Annotated[
    list[str] | None, typer.Option(help="With --dynamic: a no-motion class of the detector; repeatable.")
]
Mirrored = Annotated[bool, typer.Option("--mirrored", help="The camera image is flipped like a selfie view.")]


def _exit(run: Callable[[], int]) -> None:
    """Run a node and exit with its code; WigwagError → message on stderr, exit 2; Ctrl-C
    while starting: 130."""
    try:
        code = run()
    except WigwagError as err:
        errors.print(f"[red]error:[/red] {err}", highlight=False, soft_wrap=True)
        code = 2
    except KeyboardInterrupt:
        # Only before a node has its signal handlers (while it starts); a controller has
        # already sent its robot a stop on the way out.
        code = 130
    raise typer.Exit(code)


def estimator(
    source: Annotated[
        str, typer.Option(help="Camera index (0), video file, image folder, GIF or OpenPose JSON folder.")
    ],
    estimator: Annotated[str, typer.Option(help="auto, pose, hands or passthrough.")] = "auto",
    hands: Annotated[
        bool, typer.Option("--hands", help="With auto: MediaPipe Hands instead of Pose.")
    ] = False,
    mirrored: Mirrored = False,
    fps: Annotated[float | None, typer.Option(help="Frame rate for image and JSON folders.")] = None,
    image_size: Annotated[
        str | None, typer.Option(help="WIDTHxHEIGHT: the frames OpenPose saw; resizes images.")
    ] = None,
    max_frames: Annotated[int | None, typer.Option(help="Stop after this many frames.")] = None,
    realtime: Annotated[
        bool, typer.Option("--realtime", help="Pace a recorded source to its frame times, like a camera.")
    ] = False,
    frame_id: Annotated[str, typer.Option(help="Header frame of the keypoints and markers.")] = "camera",
    markers: Annotated[bool, typer.Option(help="Publish RViz markers on keypoints_markers.")] = True,
    reliable: Reliable = False,
    wait_for: Annotated[
        list[str] | None,
        typer.Option(help="Read no frame before this node downstream is ready (recognizer); repeatable."),
    ] = None,
    wait_timeout: Annotated[float, typer.Option(help="Seconds to wait for --wait-for nodes.")] = 30.0,
    namespace: Namespace = "/wigwag",
    domain_id: DomainId = None,
    discovery: Discovery = None,
    static_peers: StaticPeers = None,
) -> None:
    """Read a source, estimate keypoints, publish skeletons, keypoints and markers per frame."""
    from wigwag.ros.nodes import EstimatorOptions, estimator_main

    _exit(
        lambda: estimator_main(
            EstimatorOptions(
                source=source,
                estimator=estimator,
                hands=hands,
                mirrored=mirrored,
                fps=fps,
                image_size=parse_image_size(image_size),
                max_frames=max_frames,
                realtime=realtime,
                frame_id=frame_id,
                markers=markers,
                reliable=reliable,
                wait_for=tuple(wait_for or ()),
                wait_timeout=wait_timeout,
                namespace=namespace,
                domain_id=domain_id,
                discovery=discovery,
                static_peers=tuple(static_peers or ()),
            )
        )
    )


def recognizer(
    gestures: Gestures = "marshalling",
    hands: Hands = None,
    teleop: Teleop = None,
    mirrored: Mirrored = False,
    reliable: Reliable = False,
    wait_for: Annotated[
        list[str] | None,
        typer.Option(help="Say ready only once this node downstream is (controller); repeatable."),
    ] = None,
    drain: Annotated[
        float, typer.Option(help="Seconds of silence after the estimator's end before ending.")
    ] = 0.5,
    dynamic: Dynamic = None,
    labeller: Labeller = None,
    still_labels: StillLabels = None,
    namespace: Namespace = "/wigwag",
    domain_id: DomainId = None,
    discovery: Discovery = None,
    static_peers: StaticPeers = None,
) -> None:
    """Track the operator, recognize gestures, filter them: skeletons in, gestures and events out."""
    from wigwag.ros.nodes import RecognizerOptions, recognizer_main

    _exit(
        lambda: recognizer_main(
            RecognizerOptions(
                gestures=gestures,
                hands=hands,
                teleop=teleop,
                mirrored=mirrored,
                reliable=reliable,
                wait_for=tuple(wait_for or ()),
                drain=drain,
                namespace=namespace,
                domain_id=domain_id,
                dynamic=dynamic,
                labeller=labeller,
                still_labels=tuple(still_labels or ()),
                discovery=discovery,
                static_peers=tuple(static_peers or ()),
            )
        )
    )


def controller(
    gestures: Gestures = "marshalling",
    hands: Hands = None,
    teleop: Teleop = None,
    automaton: Annotated[
        str | None,
        typer.Option(help="Drive a gesture-sequence automaton instead of teleop: name (warehouse) or file."),
    ] = None,
    world: Annotated[str | None, typer.Option(help="Simulator map (sim): name or YAML.")] = None,
    robot: Annotated[str, typer.Option(help="Robot back end: ros2, sim or log.")] = "ros2",
    robot_namespace: Annotated[str, typer.Option(help="ROS namespace of the robot's topics.")] = "/",
    cmd_vel_topic: Annotated[
        str, typer.Option(help="Where the ros2 robot's Twists go (a guard relays cmd_vel_in to cmd_vel).")
    ] = "cmd_vel_in",
    stamped: Annotated[bool, typer.Option("--stamped", help="TwistStamped instead of Twist.")] = False,
    log: Annotated[Path | None, typer.Option(help="Write one JSON line per frame here.")] = None,
    input_timeout: Annotated[
        float, typer.Option(help="Seconds without events before the robot is stopped.")
    ] = 0.5,
    wait_robot: Annotated[
        bool, typer.Option("--wait-robot", help="Say ready only once the robot's cmd_vel has a subscriber.")
    ] = False,
    reliable: Reliable = False,
    drain: Annotated[
        float, typer.Option(help="Seconds of silence after the recognizer's end before ending.")
    ] = 0.5,
    namespace: Namespace = "/wigwag",
    domain_id: DomainId = None,
    discovery: Discovery = None,
    static_peers: StaticPeers = None,
) -> None:
    """Turn events into robot commands (teleop or automaton) and drive the robot; always leaves it stopped."""
    from wigwag.ros.nodes import ControllerOptions, controller_main

    _exit(
        lambda: controller_main(
            ControllerOptions(
                gestures=gestures,
                hands=hands,
                teleop=teleop,
                automaton=automaton,
                world=world,
                robot=robot,
                robot_namespace=robot_namespace,
                cmd_vel_topic=cmd_vel_topic,
                stamped=stamped,
                log=log,
                input_timeout=input_timeout,
                wait_robot=wait_robot,
                reliable=reliable,
                drain=drain,
                namespace=namespace,
                domain_id=domain_id,
                discovery=discovery,
                static_peers=tuple(static_peers or ()),
            )
        )
    )


def guard(
    input: Annotated[str, typer.Option(help="Topic the commands come in on.")] = "cmd_vel_in",
    output: Annotated[str, typer.Option(help="The robot's cmd_vel.")] = "cmd_vel",
    watchdog: Annotated[float, typer.Option(help="Seconds of silent input before one zero Twist.")] = 0.5,
    max_rate: Annotated[float | None, typer.Option(help="At most this many Twists per second.")] = None,
    max_linear: Annotated[float | None, typer.Option(help="Clamp linear components (m/s).")] = None,
    max_angular: Annotated[float | None, typer.Option(help="Clamp angular components (rad/s).")] = None,
    stamped: Annotated[bool, typer.Option("--stamped", help="TwistStamped on both topics.")] = False,
    namespace: Annotated[str, typer.Option(help="ROS namespace of the robot's topics.")] = "/",
    domain_id: DomainId = None,
    discovery: Discovery = None,
    static_peers: StaticPeers = None,
) -> None:
    """Relay Twists to the robot; one zero Twist when the input goes silent, and on exit."""
    from wigwag.ros.guard import GuardOptions, guard_main

    _exit(
        lambda: guard_main(
            GuardOptions(
                input=input,
                output=output,
                watchdog=watchdog,
                max_rate=max_rate,
                max_linear=max_linear,
                max_angular=max_angular,
                stamped=stamped,
                namespace=namespace,
                domain_id=domain_id,
                discovery=discovery,
                static_peers=tuple(static_peers or ()),
            )
        )
    )


def launch(
    source: Annotated[
        str, typer.Option(help="Camera index (0), video file, image folder, GIF or OpenPose JSON folder.")
    ],
    gestures: Gestures = "marshalling",
    hands: Hands = None,
    dynamic: Dynamic = None,
    labeller: Labeller = None,
    still_labels: StillLabels = None,
    teleop: Teleop = None,
    automaton: Annotated[
        str | None, typer.Option(help="Drive a gesture-sequence automaton instead of teleop.")
    ] = None,
    mirrored: Mirrored = False,
    fps: Annotated[float | None, typer.Option(help="Frame rate for image and JSON folders.")] = None,
    max_frames: Annotated[int | None, typer.Option(help="Stop after this many frames.")] = None,
    realtime: Annotated[
        bool, typer.Option("--realtime", help="Pace a recorded source to its frame times, like a camera.")
    ] = False,
    robot: Annotated[str, typer.Option(help="Robot back end: ros2 (behind a guard), sim or log.")] = "ros2",
    robot_namespace: Annotated[str, typer.Option(help="ROS namespace of the robot's topics.")] = "/",
    stamped: Annotated[bool, typer.Option("--stamped", help="TwistStamped instead of Twist.")] = False,
    watchdog: Annotated[float, typer.Option(help="The guard's watchdog in seconds.")] = 0.5,
    log: Annotated[
        Path | None, typer.Option(help="The controller writes one JSON line per frame here.")
    ] = None,
    reliable: Reliable = False,
    namespace: Namespace = "/wigwag",
    discovery: Discovery = None,
    static_peers: StaticPeers = None,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Print the four equivalent commands and exit.")
    ] = False,
) -> None:
    """Run the pipeline split into ROS 2 nodes (estimator, recognizer, controller, guard) on one source."""
    from wigwag.ros.nodes import LaunchOptions, launch_commands, launch_main

    def run() -> int:
        options = LaunchOptions(
            source=source,
            gestures=gestures,
            hands=hands,
            dynamic=dynamic,
            labeller=labeller,
            still_labels=tuple(still_labels or ()),
            teleop=teleop,
            automaton=automaton,
            mirrored=mirrored,
            fps=fps,
            max_frames=max_frames,
            realtime=realtime,
            robot=robot,
            robot_namespace=robot_namespace,
            stamped=stamped,
            watchdog=watchdog,
            log=log,
            reliable=reliable,
            namespace=namespace,
            discovery=discovery,
            static_peers=tuple(static_peers or ()),
        )
        if dry_run:
            for argv in launch_commands(options, program=("wigwag", "node")).values():
                typer.echo(shlex.join(argv))
            return 0
        return launch_main(options)

    _exit(run)


for _app in (node_app, standalone_app):
    for _command in (estimator, recognizer, controller, guard):
        _app.command(_command.__name__)(_command)
standalone_app.command("launch")(launch)


def main() -> None:
    """``python -m wigwag.ros.cli_nodes``: the node commands and ``launch``."""
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    standalone_app()


if __name__ == "__main__":
    main()
