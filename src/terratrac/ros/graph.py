"""What terratrac's ROS 2 faces share: rclpy loaded lazily, QoS profiles, signals, spinning.

The ROS 2 commands (``terratrac replay``, ``terratrac node``) run in a live
graph with rclpy from the package index (the ``ros`` extra,
``pip install -e '.[ros]'`` in the terratrac checkout). This module is the one
place that

- imports rclpy and the message packages, lazily, turning a missing extra into
  one line (:class:`RosUnavailableError`, exit 2 at the command line):
  :func:`require_rclpy`, :func:`message_class`;
- defines the QoS profiles (:func:`sensor_qos` for live sensor inputs,
  :func:`output_qos` for results, :func:`replay_qos` for lossless replays);
- starts and stops ROS: :func:`ros_session` initialises an own rclpy context
  with ``signal_handler_options=SignalHandlerOptions.NO`` and installs
  SIGINT/SIGTERM handlers of its own (:class:`StopSignals`) *before* rclpy is
  imported, so that a signal during start-up is seen too; the work then runs in
  a ``spin_once`` loop (:meth:`RosSession.spin_until`) that checks the signal
  flag between waits of at most :data:`SPIN_PERIOD_S`. Measured on the live node:
  rclpy's default handlers hung one start-up in ten on SIGTERM; this scheme
  exited within 0.2 s every time;
- converts stamps (:func:`stamp_ns`, :func:`time_msg`).

A stop by signal raises :class:`Interrupted`, whose ``exit_code`` is the
shell's ``128 + signal`` (130 for SIGINT, as :mod:`terratrac.cli._common`
returns on Ctrl-C; 143 for SIGTERM).
"""

from __future__ import annotations

import contextlib
import importlib
import signal
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from types import FrameType, ModuleType
from typing import TYPE_CHECKING

from terratrac.errors import TerratracError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from rclpy.context import Context
    from rclpy.executors import Executor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile

__all__ = [
    "INSTALL_HINT",
    "OUTPUT_DEPTH",
    "SENSOR_DEPTH",
    "SPIN_PERIOD_S",
    "Interrupted",
    "RosSession",
    "RosUnavailableError",
    "StopSignals",
    "input_qos_name",
    "message_class",
    "output_qos",
    "replay_qos",
    "require_rclpy",
    "results_qos",
    "ros_session",
    "sensor_qos",
    "stamp_ns",
    "time_msg",
]

INSTALL_HINT = "pip install -e '.[ros]' in the terratrac checkout (the ros extra)"
"""How to install what the ROS 2 commands need (terratrac is not on a package index)."""

SENSOR_DEPTH = 10
"""History depth [messages] of sensor inputs: the newest few samples matter, old ones not."""

OUTPUT_DEPTH = 10
"""History depth [messages] of reliable outputs (a late reader gets none of them: volatile)."""

SPIN_PERIOD_S = 0.05
"""Longest wait [s] of one ``spin_once``: the signal flag is checked at least this often."""

_NS_PER_S = 1_000_000_000


class RosUnavailableError(TerratracError):
    """rclpy or a ROS 2 message package cannot be imported (the ``ros`` extra is missing)."""


class Interrupted(Exception):  # noqa: N818 - a stop, not an error
    """The process got SIGINT or SIGTERM; the command stops and exits ``128 + signum``.

    Parameters
    ----------
    signum
        The signal number (``signal.SIGINT``, ``signal.SIGTERM``).
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__("interrupted" if self.signum == signal.SIGINT else "terminated")

    @property
    def exit_code(self) -> int:
        """The shell's exit status of a process ended by the signal: 130, 143."""
        return 128 + self.signum


def require_rclpy() -> ModuleType:
    """Import and return :mod:`rclpy`, or say in one line how to install it.

    Returns
    -------
    module
        :mod:`rclpy`.

    Raises
    ------
    RosUnavailableError
        If rclpy (or its middleware) cannot be imported; the message names what
        is missing and :data:`INSTALL_HINT`.
    """
    try:
        return importlib.import_module("rclpy")
    except ImportError as err:
        missing = err.name or str(err).splitlines()[0]
        raise RosUnavailableError(
            f"ROS 2 (rclpy) is not installed ({missing} missing): {INSTALL_HINT}"
        ) from None


def message_class(msgtype: str) -> type:
    """Return the rclpy message class of a ROS 2 type name.

    Parameters
    ----------
    msgtype
        ``"sensor_msgs/msg/Range"`` (the rosbags spelling) or ``"sensor_msgs/Range"``.

    Returns
    -------
    type
        The generated Python class, e.g. :class:`sensor_msgs.msg.Range`.

    Raises
    ------
    RosUnavailableError
        If the message package is not installed or has no such type.
    """
    package, *_, name = msgtype.split("/")
    try:
        module = importlib.import_module(f"{package}.msg")
        cls = getattr(module, name)
    except (ImportError, AttributeError):
        raise RosUnavailableError(
            f"ROS 2 message type {msgtype} is not installed: {INSTALL_HINT}"
        ) from None
    if not isinstance(cls, type):  # pragma: no cover - a generated module always has classes
        raise RosUnavailableError(f"{msgtype} is not a message class")
    return cls


def _qos(*, reliable: bool, depth: int | None) -> QoSProfile:
    require_rclpy()
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if depth is None else HistoryPolicy.KEEP_LAST,
        depth=0 if depth is None else depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


def sensor_qos(depth: int = SENSOR_DEPTH) -> QoSProfile:
    """QoS of a live sensor input: best effort, keep the last ``depth`` messages, volatile.

    A reader with this profile also matches a reliable writer (then it gets
    the samples best effort: a slow reader loses the oldest ones).
    """
    return _qos(reliable=False, depth=depth)


def output_qos(depth: int = OUTPUT_DEPTH) -> QoSProfile:
    """QoS of a result topic: reliable, keep the last ``depth`` messages, volatile."""
    return _qos(reliable=True, depth=depth)


def replay_qos() -> QoSProfile:
    """QoS of a lossless replay (``terratrac replay``): reliable, keep all, volatile.

    With *keep all* on both sides, a writer keeps every sample until every
    matched reliable reader has acknowledged it, and a reader does not drop
    unread samples for newer ones, so nothing is lost however fast the replay
    publishes (``--rate 0``) or however slowly the reader takes its samples;
    memory, not samples, is what a slow reader costs (at most the whole bag,
    about 100 bytes per message). A reader must use this profile too (a
    best-effort or keep-last reader gets a best-effort share), and exist
    before publishing starts (volatile: ``--wait-for-subscribers``).
    """
    return _qos(reliable=True, depth=None)


def results_qos(input_names: Iterable[str]) -> QoSProfile:
    """QoS of a node's results given its inputs' (:func:`input_qos_name` of each).

    A replay delivered reliably is passed on reliably: when every input is
    ``"replay"``, the results are :func:`replay_qos` (keep all: a subscriber that
    falls behind a burst at ``--rate 0`` gets every result, the writer holding them
    until it acknowledges), else :func:`output_qos` (a live robot's results: the
    newest :data:`OUTPUT_DEPTH` matter, and a slow subscriber must not hold the
    node back).
    """
    names = list(input_names)
    return replay_qos() if names and all(n == "replay" for n in names) else output_qos()


def input_qos_name(node: Node, topic: str, choice: str) -> str:
    """Return the QoS an input subscribes with: ``"replay"`` or ``"sensor"``.

    Parameters
    ----------
    node
        The subscribing node (it has discovered the topic's publishers).
    topic
        The input topic.
    choice
        ``"replay"`` or ``"sensor"`` (returned as is), or ``"auto"``:
        ``"replay"`` (:func:`replay_qos`) when every publisher of the topic is
        reliable, such as ``terratrac replay``'s (a reliable reader gets every
        message they send), else ``"sensor"`` (:func:`sensor_qos`: a reliable
        reader would not match a best-effort publisher).
    """
    if choice != "auto":
        return choice
    from rclpy.qos import ReliabilityPolicy

    publishers = node.get_publishers_info_by_topic(topic)
    reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
    return "replay" if publishers and reliable else "sensor"


def stamp_ns(stamp: object) -> int:
    """Return a ``builtin_interfaces/Time`` (rclpy or rosbags) as integer nanoseconds."""
    sec = int(getattr(stamp, "sec"))  # noqa: B009 - both message flavours, untyped
    nanosec = int(getattr(stamp, "nanosec"))  # noqa: B009
    return sec * _NS_PER_S + nanosec


def time_msg(ns: int) -> object:
    """Return an rclpy ``builtin_interfaces/msg/Time`` for integer nanoseconds (floor division)."""
    cls = message_class("builtin_interfaces/msg/Time")
    return cls(sec=int(ns // _NS_PER_S), nanosec=int(ns % _NS_PER_S))


@dataclass
class StopSignals:
    """SIGINT and SIGTERM handlers that only note the signal; the loops check it.

    Attributes
    ----------
    signum
        The first signal received, None until one is.
    """

    signum: int | None = None
    _previous: dict[int, object] = field(default_factory=dict, repr=False)

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        if self.signum is None:
            self.signum = signum

    def install(self) -> None:
        """Replace the SIGINT and SIGTERM handlers (main thread only)."""
        for signum in (signal.SIGINT, signal.SIGTERM):
            self._previous[signum] = signal.signal(signum, self._handle)

    def restore(self) -> None:
        """Put back the handlers :meth:`install` replaced."""
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)  # type: ignore[arg-type]  # what signal() returned
        self._previous.clear()

    @property
    def requested(self) -> bool:
        """A signal asked the process to stop."""
        return self.signum is not None

    def check(self) -> None:
        """Raise :class:`Interrupted` if a signal arrived.

        Raises
        ------
        Interrupted
            With the signal received.
        """
        if self.signum is not None:
            raise Interrupted(self.signum)


@dataclass
class RosSession:
    """An initialised rclpy context with its executor and the process's stop signals.

    Made by :func:`ros_session`; create nodes with :meth:`node` (they belong
    to :attr:`context` and are spun by :attr:`executor`).

    Attributes
    ----------
    rclpy
        The :mod:`rclpy` module.
    context
        The session's own rclpy context.
    executor
        A single-threaded executor of that context.
    signals
        The stop flag set by SIGINT and SIGTERM.
    """

    rclpy: ModuleType
    context: Context
    executor: Executor
    signals: StopSignals
    _nodes: list[Node] = field(default_factory=list, repr=False)

    def node(self, name: str, **options: object) -> Node:
        """Create a node in this session's context and add it to the executor.

        Parameters
        ----------
        name
            Node name.
        **options
            Other keyword arguments of :class:`rclpy.node.Node` (``namespace``,
            ``parameter_overrides``, ...).
        """
        from rclpy.node import Node

        created = Node(name, context=self.context, **options)  # type: ignore[arg-type]
        self.executor.add_node(created)
        self._nodes.append(created)
        return created

    def check(self) -> None:
        """Raise :class:`Interrupted` if a stop signal arrived (see :class:`StopSignals`)."""
        self.signals.check()

    def spin_once(self, timeout_s: float = SPIN_PERIOD_S) -> None:
        """Run at most one ready callback, waiting up to ``timeout_s``, then check the signals.

        Raises
        ------
        Interrupted
            If SIGINT or SIGTERM arrived.
        """
        self.signals.check()
        self.executor.spin_once(timeout_sec=timeout_s)
        self.signals.check()

    def spin_until(
        self,
        done: Callable[[], bool],
        timeout_s: float | None = None,
        period_s: float = SPIN_PERIOD_S,
    ) -> bool:
        """Spin until ``done()`` holds or ``timeout_s`` passes.

        Parameters
        ----------
        done
            Checked before each wait.
        timeout_s
            Longest time to spin [s]; None spins until ``done()`` or a signal.
        period_s
            Longest single wait [s] (the signals are checked at least this often).

        Returns
        -------
        bool
            True if ``done()`` held, False on the timeout.

        Raises
        ------
        Interrupted
            If SIGINT or SIGTERM arrived.
        """
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            self.signals.check()
            if done():
                return True
            wait = period_s
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                wait = min(wait, left)
            self.executor.spin_once(timeout_sec=wait)

    def sleep(self, seconds: float) -> None:
        """Spin for ``seconds`` (callbacks run meanwhile), checking the signals.

        Raises
        ------
        Interrupted
            If SIGINT or SIGTERM arrived.
        """
        self.spin_until(lambda: False, timeout_s=seconds)

    def close(self) -> None:
        """Destroy the nodes, the executor and the context (idempotent)."""
        for created in self._nodes:
            self.executor.remove_node(created)
            created.destroy_node()
        self._nodes.clear()
        self.executor.shutdown(timeout_sec=0.0)
        self.rclpy.try_shutdown(context=self.context)


@contextlib.contextmanager
def ros_session(ros_args: Sequence[str] | None = None) -> Iterator[RosSession]:
    """Start ROS 2 for one command: signal handlers, rclpy, a context and an executor.

    The SIGINT/SIGTERM handlers (:class:`StopSignals`) are installed first,
    then rclpy is imported and initialised with
    ``signal_handler_options=SignalHandlerOptions.NO`` (rclpy installs none of
    its own); a signal during these steps stops the session as soon as they
    return. On exit the nodes, executor and context are destroyed and the
    previous signal handlers restored.

    Parameters
    ----------
    ros_args
        Arguments for rclpy (``["--ros-args", "--params-file", "p.yaml"]``);
        None gives rclpy none.

    Yields
    ------
    RosSession
        The running session.

    Raises
    ------
    RosUnavailableError
        If the ``ros`` extra is not installed.
    Interrupted
        If SIGINT or SIGTERM arrived (during start-up or while the body runs
        and checks, see :meth:`RosSession.check`).
    """
    signals = StopSignals()
    signals.install()
    try:
        rclpy = require_rclpy()
        signals.check()
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        context = Context()
        rclpy.init(
            args=None if ros_args is None else ["terratrac", *ros_args],
            context=context,
            signal_handler_options=SignalHandlerOptions.NO,
        )
        session = RosSession(rclpy, context, SingleThreadedExecutor(context=context), signals)
        try:
            signals.check()
            yield session
        finally:
            session.close()
    finally:
        signals.restore()
