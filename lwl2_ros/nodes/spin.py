"""Running node processes: the executor, the spin loop, signals and clean shutdown."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TypeVar

from rclpy.executors import Executor
from rclpy.node import Node

from lwl2_ros.core.errors import Lwl2Error

from .errors import NodeConfigError

EXECUTORS = ("events", "single", "multi")

NodeT = TypeVar("NodeT", bound=Node)
"""The node class `run_nodes` builds: its callbacks get the nodes as they were made."""


def make_executor(threads: int = 1, kind: str | None = None) -> Executor:
    """The executor of a node process: `kind`, else $LWL2_EXECUTOR = events (default: rclpy's C++ EventsExecutor, driven
    by spin_once; it dispatches a message for about half the CPU of the Python SingleThreadedExecutor: at
    240 Hz on two cores the separate node processes lose nothing under it in a quiet minute, ~40% under the
    SingleThreadedExecutor), single (SingleThreadedExecutor) or multi (MultiThreadedExecutor); `threads` > 1
    means multi."""
    import os

    from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor

    kind = (kind or os.environ.get("LWL2_EXECUTOR", "events")).strip().lower()
    if kind not in EXECUTORS:
        raise NodeConfigError(f"LWL2_EXECUTOR must be one of {list(EXECUTORS)}, got {kind!r}")
    if threads > 1 or kind == "multi":
        return MultiThreadedExecutor(num_threads=max(2, threads))
    if kind == "single":
        return SingleThreadedExecutor()
    from rclpy.experimental.events_executor import EventsExecutor

    return EventsExecutor()


def spin_executor(executor: Executor, until: Callable[[], bool] | None = None) -> None:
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
    """`run_nodes` until SIGINT/SIGTERM; a configuration error exits with status 2."""
    code = run_nodes(makers, name, args, threads)
    if code:
        raise SystemExit(code)


def run_nodes(makers: Sequence[Callable[[], NodeT]], name: str, args: list[str] | None = None, threads: int = 1, *,
              done: Callable[[Sequence[NodeT]], bool] | None = None,
              exit_code: Callable[[Sequence[NodeT]], int] | None = None,
              before_destroy: Callable[[Sequence[NodeT]], None] | None = None, executor: str | None = None) -> int:
    """rclpy.init, build the nodes, spin them on one executor (`make_executor`; `executor` names its kind instead
    of $LWL2_EXECUTOR) until SIGINT/SIGTERM or `done(nodes)`, then clean up (`before_destroy(nodes)` first).
    Returns 2 for a configuration error, else `exit_code(nodes)` (default 0)."""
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
    nodes: list[NodeT] = []
    spinner = make_executor(threads, executor)
    code = None
    try:
        for make in makers:
            nodes.append(make())
            spinner.add_node(nodes[-1])
        freeze_startup_objects()
        spin_executor(spinner, until=lambda: stop.is_set() or (done is not None and done(nodes)))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Lwl2Error as err:  # a bad configuration: say why and exit (bad input never gets here)
        rclpy.logging.get_logger(name).fatal(str(err))
        code = 2
    except Exception:  # a callback that ran into the shutdown a signal started (publish on a dead context)
        if rclpy.ok():
            raise
    finally:
        # take the nodes off the executor first: the C++ EventsExecutor aborts the process ("Destroying callback
        # manager with callbacks remaining") when shut down with them still added
        for node in nodes:
            try:
                spinner.remove_node(node)
            except Exception as err:  # noqa: BLE001 - shutting down: report, go on with the others
                rclpy.logging.get_logger(name).warning(f"removing {node.get_name()}: {err}")
        spinner.shutdown(timeout_sec=1.0)
        if before_destroy is not None:
            before_destroy(nodes)
        for node in reversed(nodes):
            try:
                node.destroy_node()
            except Exception as err:  # noqa: BLE001 - shutting down: report, go on with the others
                rclpy.logging.get_logger(name).warning(f"destroying {node.get_name()}: {err}")
        rclpy.try_shutdown()
    if code is None:
        code = exit_code(nodes) if exit_code is not None else 0
    return code
