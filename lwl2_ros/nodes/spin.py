"""Running node processes: the executor, the spin loop, signals and clean shutdown."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from rclpy.node import Node

from lwl2_ros.core.errors import Lwl2Error

from .errors import NodeConfigError

EXECUTORS = ("events", "single", "multi")


def make_executor(threads: int = 1):
    """The executor of a node process: $LWL2_EXECUTOR = events (default: rclpy's C++ EventsExecutor, driven
    by spin_once; it dispatches a message for about half the CPU of the Python SingleThreadedExecutor: at
    240 Hz on two cores the separate node processes lose nothing under it in a quiet minute, ~40% under the
    SingleThreadedExecutor), single (SingleThreadedExecutor) or multi (MultiThreadedExecutor); `threads` > 1
    means multi."""
    import os

    from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor

    kind = os.environ.get("LWL2_EXECUTOR", "events").strip().lower()
    if kind not in EXECUTORS:
        raise NodeConfigError(f"LWL2_EXECUTOR must be one of {list(EXECUTORS)}, got {kind!r}")
    if threads > 1 or kind == "multi":
        return MultiThreadedExecutor(num_threads=max(2, threads))
    if kind == "single":
        return SingleThreadedExecutor()
    from rclpy.experimental.events_executor import EventsExecutor

    return EventsExecutor()


def spin_executor(executor, until: Callable[[], bool] | None = None) -> None:
    """Spin until the context shuts down (or `until()` is true). spin_once in a loop: the EventsExecutor's
    own spin() of these wheels does not dispatch, its spin_once does."""
    import rclpy

    while rclpy.ok() and not (until is not None and until()):
        executor.spin_once(timeout_sec=0.1)


def freeze_startup_objects() -> int:
    """Collect once, then move every object alive (models, message modules, parameters: ~60,000 in a
    retargeter process) out of the cyclic garbage collector's reach (`gc.freeze`): a full collection then
    scans only what the stream allocated since, instead of pausing the process ~40 ms (measured on this
    machine) every minute or so in the middle of a stream. Returns the number of frozen objects."""
    import gc

    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


def spin_nodes(makers: Sequence[Callable[[], Node]], name: str, args: list[str] | None = None,
               threads: int = 1) -> None:
    """rclpy.init, build the nodes, spin them on one executor (SingleThreaded, or MultiThreaded with
    `threads` > 1) until SIGINT/SIGTERM, then clean up. A configuration error exits with status 2."""
    import signal
    import threading

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    # SIGINT and SIGTERM only ask the spin loop to stop: it ends after the callback that runs, and ROS shuts
    # down after that. (rclpy's own handlers shut the context down at once, under a running callback, whose
    # next publish then fails; they would also let KeyboardInterrupt land at a random place.)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes: list[Node] = []
    executor = make_executor(threads)
    code = 0
    try:
        for make in makers:
            nodes.append(make())
            executor.add_node(nodes[-1])
        freeze_startup_objects()
        spin_executor(executor, until=stop.is_set)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Lwl2Error as err:  # a bad configuration: say why and exit (bad input never gets here)
        rclpy.logging.get_logger(name).fatal(str(err))
        code = 2
    except Exception:  # a callback that ran into the shutdown a signal started (publish on a dead context)
        if rclpy.ok():
            raise
    finally:
        # take the nodes off the executor first: the C++ EventsExecutor aborted the process once in CI
        # ("Destroying callback manager with callbacks remaining") when shut down with them still added
        for node in nodes:
            try:
                executor.remove_node(node)
            except Exception as err:  # noqa: BLE001 - shutting down: report, go on with the others
                rclpy.logging.get_logger(name).warning(f"removing {node.get_name()}: {err}")
        executor.shutdown(timeout_sec=1.0)
        for node in reversed(nodes):
            try:
                node.destroy_node()
            except Exception as err:  # noqa: BLE001 - shutting down: report, go on with the others
                rclpy.logging.get_logger(name).warning(f"destroying {node.get_name()}: {err}")
        rclpy.try_shutdown()
    if code:
        raise SystemExit(code)
