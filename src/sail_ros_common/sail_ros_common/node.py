"""The uniform ``main()`` of every node of the graph (:func:`run`)."""

import os
import signal
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

DISCOVERY_DEFAULT = "LOCALHOST"
STOP_POLL_S = 0.05           # wall seconds the spin runs at most before it sees a signal
ACK_WAIT_S = 2.0             # wall seconds, in all, to wait at stop for readers' acks
EXECUTOR_ENV = "SAIL_EXECUTOR"
"""Environment variable naming the executor: ``events`` (the default) or ``single``."""
EXECUTORS = ("events", "single")


def make_executor(choice: "str | None" = None):
    """The executor :func:`run` spins a node with: ``choice`` (default: the
    :data:`EXECUTOR_ENV` variable, else ``events``).

    ``events`` is rclpy's C++ ``EventsExecutor``: it takes each ready entity from the
    middleware's event queue instead of rebuilding a wait set in Python at every wake-up
    (docs/performance.md gives what it saves). ``single`` is rclpy's
    ``SingleThreadedExecutor``, the fallback should a user's rclpy lack the first.
    Raises ValueError for any other name.
    """
    choice = choice or os.environ.get(EXECUTOR_ENV) or "events"
    if choice == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    if choice == "single":
        return SingleThreadedExecutor()
    raise ValueError(f"{EXECUTOR_ENV} = {choice!r}: must be one of {', '.join(EXECUTORS)}")


def run(node_type, name: str, args=None) -> int:
    """The uniform ``main()`` of every node: make the node, spin it until SIGINT or
    SIGTERM, then stop in order.

    - DDS discovery stays on this machine unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` says
      otherwise (Jazzy's own default is the whole subnet); ``ROS_DOMAIN_ID`` picks the
      domain as usual.
    - A parameter or checkpoint refused at start-up exits 2 with its message (and an
      unknown :data:`EXECUTOR_ENV`).
    - The executor is :func:`make_executor`'s. Python runs a signal handler only
      between bytecodes, and the events executor waits in C++: the spin returns every
      :data:`STOP_POLL_S` so that a signal is seen within that.
    - The stop: rclpy's own signal handler shut the context down at once, under the
      running callbacks and before ``destroy_node`` (the executor then raised from a
      half-shut context, exit 1, and the last samples of a reliable writer were never
      acked: a recorder lost the plant's last periods). Here a signal only ends the
      spin; the node's reliable writers then wait up to :data:`ACK_WAIT_S` for their
      readers' acks, the node is destroyed (the power monitor writes its checkpoint),
      and only then is the context shut down.
    """
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", DISCOVERY_DEFAULT)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        executor = make_executor()
        node = node_type()
    except (ValueError, InvalidParameterValueException, InvalidParameterTypeException) as exc:
        # A value out of range, or of the wrong type (2.5 for an integer): one line.
        print(f"{name}: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except KeyboardInterrupt:            # stopped while starting (a model compiling)
        rclpy.try_shutdown()
        return 0
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    executor.add_node(node)
    never = Future()          # spin in slices of STOP_POLL_S, not one call per event
    try:
        while not stop and rclpy.ok():
            executor.spin_until_future_complete(never, timeout_sec=STOP_POLL_S)
    except ExternalShutdownException:
        pass
    finally:
        executor.shutdown()
        wait_for_acks(node, ACK_WAIT_S)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def wait_for_acks(node, budget_s: float) -> None:
    """Let ``node``'s reliable writers hear their readers' acks, ``budget_s`` in all."""
    end = time.monotonic() + budget_s
    for publisher in list(node.publishers):
        left_s = end - time.monotonic()
        if left_s <= 0.0:
            return
        try:
            publisher.wait_for_all_acked(Duration(nanoseconds=round(left_s * 1e9)))
        except Exception:  # noqa: BLE001 - a writer that cannot say is not waited for
            continue
