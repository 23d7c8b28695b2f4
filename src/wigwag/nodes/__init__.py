"""The pipeline's stages as separate ROS 2 nodes over DDS (``wigwag node <stage>``).

Where one machine is not enough, the stages of :class:`wigwag.pipeline.Pipeline` run as
processes that talk ROS 2 over Cyclone DDS (no ROS install needed)::

    estimator ──skeletons──▶ recognizer ──events──▶ controller ──cmd_vel_in──▶ guard ──cmd_vel──▶ robot

- :func:`~wigwag.nodes.estimator.estimator_main`: opens a source
  (:func:`wigwag.sources.open_source`), runs the estimator (``auto`` as ``wigwag run``
  does: MediaPipe Pose for images, Hands with ``hands``, pass-through for keypoint
  sources) and publishes every frame; a multi-person estimator (``max_people`` above 1) is
  told before each frame whom the recognizer's tracker keeps as the operator
  (:mod:`wigwag.nodes.follow`).
- :func:`~wigwag.nodes.recognizer.recognizer_main`: operator tracker, recognizer and
  stability filter, a :class:`~wigwag.stages.Perception` built by
  :func:`wigwag.app.perception_from_spec`, so they are configured exactly as in-process.
- :func:`~wigwag.nodes.controller.controller_main`: the teleop controller or a sequencer
  over an automaton and a robot back end, an :class:`~wigwag.stages.Actuation` built by
  :func:`wigwag.app.actuation_from_spec` (``ros2`` by default: :class:`Ros2Robot`
  publishing on ``cmd_vel_in``, for a guard in front; or ``sim``, ``log``), and the same
  ``--log`` JSONL lines :class:`~wigwag.pipeline.Pipeline` writes.
- the guard: :func:`wigwag.nodes.guard.guard_main`, a relay of Twists with a watchdog and
  limits; :mod:`wigwag.nodes.guard_process` runs it beside a single ``wigwag run --robot
  ros2``. Both import only :mod:`wigwag.ros` and the base modules (none of the pipeline,
  nor the rest of this package), so the run path (:mod:`wigwag.app`) imports them when it
  starts a guard.
- :mod:`wigwag.nodes.launch` starts them all (``wigwag launch``), :mod:`wigwag.nodes.options`
  holds the checks that depend on the node (each node takes the pipeline spec itself,
  :class:`wigwag.spec.PipelineSpec`, validated there) and the guard's options read from a
  spec, :mod:`wigwag.nodes.topics` the topic names, their QoS and the ``status`` handshake,
  and :mod:`wigwag.cli.nodes` the ``wigwag node`` commands.

**Topics** (relative ones in ``namespace``, ``/wigwag`` by default; the robot's under
``robot.namespace``). JSON layouts are in :mod:`wigwag.codec.jsonl`, ``operator``'s in
:mod:`wigwag.codec.operator_topic`.

================== ============================== ================================ ============
topic              type                           what                             QoS
================== ============================== ================================ ============
skeletons          std_msgs/String                JSON per frame, lossless         sensor data
keypoints          geometry_msgs/PoseArray        one per skeleton per frame       sensor data
keypoints_markers  visualization_msgs/MarkerArray one per frame with skeletons     sensor data
gestures           std_msgs/String                JSON per frame: names and scores commands
events             std_msgs/String                JSON per frame: stable event or  commands
                                                  null, operator present, gestures
commands           std_msgs/String                JSON per frame with commands     commands
automaton_state    std_msgs/String                JSON when the sequencer reports  latched
status             std_msgs/String                JSON: a node is ready, or ended  latched
operator           std_msgs/String                JSON per frame: the tracker's    reliable,
                                                  operator, back to the estimator  keep last 1
cmd_vel_in         geometry_msgs/Twist            the controller's robot           commands
================== ============================== ================================ ============

QoS: "sensor data" is best effort, keep last 5; "commands" reliable, keep last 10;
"latched" reliable, transient local, keep last 1 (see :mod:`wigwag.ros.qos`). With
``reliable`` (give it to both ends) ``skeletons`` and ``events`` are reliable, keep last
1000: no frame is lost while the next stage keeps up within 1000 frames, which is what a
recorded input needs to give the in-process commands (the tests use it).

**Time.** Every stage takes the frame time ``t`` from the messages (``skeletons`` and
``events`` carry it exactly; PoseArray and marker headers carry it as stamps), so a split
run gives the commands of the in-process run at the same times. Only two things read a
clock, both at the process boundary: the controller's input watchdog (no ``events`` for
``input_timeout`` seconds of arrival time: the recognizer died or the network broke) and
the optional real-time pacing of a recorded source.

**One message per frame.** ``events`` carries every frame, with ``event: null`` when no
gesture is stable, because the controller steps once per frame as in-process: that is what
runs its deadman (a stable gesture gone for ``deadman_timeout`` of frame time) and lets a
sequencer watch its tasks.

**End of stream.** When the source ends, the estimator writes ``{"end": true, "frames": n,
"t": last_t}`` on ``skeletons`` after the last frame; the recognizer forwards it on
``gestures`` and ``events``; the controller then stops the robot and exits. Each node also
announces ``{"node": name, "state": "end"}`` on ``status``; when the in-band marker is
lost (best effort), a node ends ``drain`` seconds after its upstream's status says so.

**Start-up without losing frames.** A reader that has not yet discovered a writer drops
what it sends (ros2/rmw_cyclonedds#367). So each node announces ``{"state": "ready"}`` on
``status`` once its input has a matched writer (and, for ``wait_for`` nodes downstream,
once they are ready); the estimator reads no frame before the nodes in its ``wait_for``
are ready. ``launch`` chains them: estimator waits for the recognizer, which waits for the
controller, which (ros2 robot) waits for the guard.

**Stopping.** SIGTERM, SIGHUP and SIGINT end every node cleanly with exit code 0; a
controller always leaves the robot stopped (its robot's ``close`` sends a zero Twist), also when the
run fails. An estimator or recognizer stopped by a signal writes no end marker: the
controller's watchdog stops the robot and it waits for input to come back. Under
``launch``, a guard that dies is started again, and a starting guard sends the base a
zero Twist first (see :mod:`wigwag.nodes.guard` for what the base itself must do when no
guard is left).

**Latency stamps.** Messages carry ``time.monotonic_ns()`` fields (``read_ns``,
``received_ns``, ``execute_ns``, ``sent_ns``); on one machine they give each hop's latency
(``benchmarks/bench_nodes.py``), and the controller's ``--log`` each event's latency as
``wigwag run`` writes it (:mod:`wigwag.nodes.controller`).

``wigwag launch --source video.mp4`` is these four commands, started downstream first
(``--dry-run`` prints them; the defaults say the rest: the guard relays ``/cmd_vel_in`` to
``/cmd_vel`` with a 0.5 s watchdog, the controller drives a ``ros2`` robot on
``/cmd_vel_in`` with the marshalling gestures)::

    wigwag node guard --namespace /
    wigwag node controller --wait-robot --namespace /wigwag
    wigwag node recognizer --wait-for controller --namespace /wigwag
    wigwag node estimator --source video.mp4 --wait-for recognizer --namespace /wigwag

Run by hand they may start in any order and on different machines of one DDS domain.

Importing this package imports nothing; its modules but ``cli`` need the ``cyclonedds``
package.
"""
