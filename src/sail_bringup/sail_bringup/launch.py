"""Launch a graph of node processes: our replacement for `ros2 launch`, which the PyPI
wheels do not ship.

- Starts each node as its own process, from its installed executable (found through
  the ament index, as `ros2 run` does), with its YAML parameter files and remappings.
- Waits until every node has joined the graph (seen by a probe node over DDS).
- Passes SIGINT and SIGTERM on to the nodes, and stops them in reverse order; a node
  whose launcher dies (even by SIGKILL) gets SIGTERM from the kernel (Linux).
- Reports a node that died: :meth:`Graph.check` raises :class:`NodeDied`, and the
  command-line entry exits non-zero.

Command line::

    launch [FILE.launch.yaml] [NAME:=VALUE ...]   (console script of sail_bringup; ./sail launch)

FILE.launch.yaml is a launch file in ``ros2 launch``'s YAML frontend (the subset that
:mod:`.launch_file` reads); the default is the installed
``share/sail_bringup/launch/sail.launch.yaml``, and ``NAME:=VALUE`` sets its arguments,
as with ``ros2 launch sail_bringup sail.launch.yaml NAME:=VALUE``.

From Python, a :class:`NodeSpec` may also carry a command ``prefix`` (e.g.
``["ip", "netns", "exec", "NS"]`` to start the node in a network namespace; the prefix
must exec the node, so that signals reach it) and ``env`` entries added to the graph's
environment for that node only.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from .launch_file import NodeSpec  # noqa: F401  (the launcher's node, re-exported)


class NodeDied(RuntimeError):
    """A node process exited while the graph was meant to be running."""


class GraphTimeout(RuntimeError):
    """The graph did not come up in time."""


def _libc_prctl():
    """libc's ``prctl``, bound once here: the child between fork and exec only calls it
    (loading a library there could take a lock another thread of the parent held)."""
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):     # pragma: no cover - a libc without prctl
        return None


_PRCTL = _libc_prctl()
PR_SET_PDEATHSIG = 1
"""prctl(2): the signal the kernel sends a process when the thread that started it ends."""


def _die_with_parent() -> None:
    """``preexec_fn`` of every node: SIGTERM when the launcher dies, however it dies
    (a SIGKILL cannot be passed on), so no node outlives its graph. Kept across the
    exec, and across a ``prefix`` that execs the node."""
    _PRCTL(PR_SET_PDEATHSIG, signal.SIGTERM)


FAST_DDS_PROFILE = "fastdds_profiles.xml"
"""The nodes' Fast DDS profile, in ``share/sail_bringup/config`` (see the file)."""
_FAST_DDS_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE",
                       "RMW_FASTRTPS_USE_QOS_FROM_XML", "RMW_FASTRTPS_PUBLICATION_MODE")


def dds_environment(env: dict) -> dict:
    """``env`` for the graph's nodes: with our Fast DDS profile (history memory
    allocated per sample and freed with it: memory stays flat under a flood of huge
    samples), unless it names another rmw than Fast DDS or a profile of its own (the
    user's configuration wins)."""
    rmw = env.get("RMW_IMPLEMENTATION") or "rmw_fastrtps_cpp"
    if not rmw.startswith("rmw_fastrtps") or any(env.get(k) for k in _FAST_DDS_VARIABLES):
        return env
    from .paths import config_file

    profile = config_file(FAST_DDS_PROFILE)
    if not profile.is_file():
        return env
    return {**env, "FASTRTPS_DEFAULT_PROFILES_FILE": str(profile),
            "RMW_FASTRTPS_USE_QOS_FROM_XML": "1"}


THIS_PROCESS = "run"
"""The key of the process that started the graph in :meth:`Graph.cpu_seconds`."""


class Graph:
    """A set of running node processes. Use as a context manager."""

    def __init__(self, specs, *, env=None, log_dir: "Path | None" = None):
        self.specs = list(specs)
        self.env = dds_environment(dict(os.environ if env is None else env))
        self.log_dir = Path(log_dir) if log_dir else None
        self.procs: dict = {}
        self._logs = []

    # -- lifecycle -----------------------------------------------------------------
    def start(self) -> "Graph":
        for spec in self.specs:
            out = subprocess.DEVNULL
            if self.log_dir is not None:
                self.log_dir.mkdir(parents=True, exist_ok=True)
                out = open(self._log_path(spec.key), "wb")
                self._logs.append(out)
            self.procs[spec.key] = self._popen(spec, out)
        return self

    def _popen(self, spec, out) -> subprocess.Popen:
        # The kernel ties each node to the thread that starts it: start and restart
        # from the thread that owns the graph (the main thread, in our tools).
        return subprocess.Popen(spec.command(), env={**self.env, **spec.env}, stdout=out,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                preexec_fn=_die_with_parent if _PRCTL else None)

    def wait_until_up(self, timeout_s: float = 20.0, probe_node=None, stop=None) -> None:
        """Block until every node is visible in the ROS graph by its fully qualified name
        (two controllers in two namespaces are two nodes), or raise GraphTimeout.

        ``probe_node``: an rclpy node to look with; if None, a temporary one is made in a
        context of its own that installs no signal handlers and is shut down afterwards
        (a live context left behind, or rclpy's handlers, would decide how this process
        reacts to SIGTERM). ``stop``: a callable; when it returns true, stop waiting.
        """
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        context = None
        if probe_node is None:
            context = rclpy.Context()
            rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
            probe_node = rclpy.create_node("_sail_launch_probe", context=context)
        try:
            wanted = {"/" + s.key for s in self.specs}
            deadline = time.monotonic() + timeout_s
            while not (stop and stop()):
                self.check()
                seen = {fqn(ns, name)
                        for name, ns in probe_node.get_node_names_and_namespaces()}
                if wanted <= seen:
                    return
                if time.monotonic() > deadline:
                    raise GraphTimeout(f"nodes not up after {timeout_s} s: "
                                       f"{sorted(wanted - seen)}")
                time.sleep(0.05)  # graph discovery runs in the DDS threads; no spin needed
        finally:
            if context is not None:
                probe_node.destroy_node()
                rclpy.shutdown(context=context)

    def check(self) -> None:
        """Raise NodeDied if any node has exited."""
        for name, proc in self.procs.items():
            rc = proc.poll()
            if rc is not None:
                raise NodeDied(f"node '{name}' exited with code {rc}" + self._tail(name))

    def stop(self, timeout_s: float = 5.0) -> dict:
        """SIGINT every node (reverse start order), then SIGKILL stragglers.

        Returns ``{name: exit code}``.
        """
        for proc in reversed(list(self.procs.values())):
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + timeout_s
        codes = {}
        for name, proc in self.procs.items():
            try:
                codes[name] = proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                codes[name] = proc.wait()
        for f in self._logs:
            f.close()
        return codes

    def cpu_seconds(self) -> dict:
        """``{key: CPU seconds (user + system)}`` each running node has used so far, from
        ``/proc/PID/stat`` (Linux; only :data:`THIS_PROCESS` elsewhere), and this process
        (the graph's client) under :data:`THIS_PROCESS`. The profile of a run
        (:mod:`.graph_profile`) is the difference of two such samples."""
        tick_s = 1.0 / os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 0.0
        out = {THIS_PROCESS: time.process_time()}
        for key, proc in self.procs.items():
            try:
                # Fields after the command's ")" (which may hold spaces): utime and stime
                # are the 12th and 13th (proc(5): fields 14 and 15 of the line).
                fields = Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
                out[key] = (int(fields[11]) + int(fields[12])) * tick_s
            except (OSError, IndexError, ValueError):
                continue
        return out

    def kill(self, name: str) -> None:
        """SIGKILL one node (fault injection); ``name``: its :attr:`NodeSpec.key`."""
        self.procs[name].kill()
        self.procs[name].wait()

    def restart(self, name: str) -> None:
        """Start node ``name`` again with the same command (after it died or was killed),
        as a supervisor would; its log file is appended to."""
        if self.procs[name].poll() is None:
            raise RuntimeError(f"node '{name}' is still running")
        spec = next(s for s in self.specs if s.key == name)
        out = subprocess.DEVNULL
        if self.log_dir is not None:
            out = open(self._log_path(name), "ab")
            self._logs.append(out)
        self.procs[name] = self._popen(spec, out)

    def _tail(self, name: str, lines: int = 15) -> str:
        if self.log_dir is None:
            return ""
        path = self._log_path(name)
        text = path.read_text(errors="replace").splitlines()[-lines:] if path.exists() else []
        return ("; last lines of its log:\n  " + "\n  ".join(text)) if text else ""

    def _log_path(self, key: str) -> Path:
        return self.log_dir / (key.replace("/", ".") + ".log")

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
        return False


def fqn(namespace: str, name: str) -> str:
    """A node's fully qualified name from its namespace and name."""
    return namespace.rstrip("/") + "/" + name


def _fqns(infos) -> set:
    return {fqn(i.node_namespace, i.node_name) for i in infos}


def wait_until_wired(node, graph: Graph, edges, timeout_s: float = 15.0) -> None:
    """Block until every publisher and subscriber of ``edges`` (``(topic, publisher,
    subscriber)``, nodes by fully qualified name; a bare name is in the root namespace)
    is seen in the graph.

    A node's name shows before its endpoints are discovered by the others. The books no
    longer depend on it (``reflectivity_applied`` and ``energy`` are transient-local, and
    the controller re-sends a command a waiting plant did not get), but a turn that
    starts wired starts on time, and its recording is whole.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        graph.check()
        missing = [(t, p, s) for t, p, s in edges
                   if "/" + p.lstrip("/") not in _fqns(node.get_publishers_info_by_topic(t))
                   or "/" + s.lstrip("/") not in _fqns(node.get_subscriptions_info_by_topic(t))]
        if not missing:
            return
        if time.monotonic() > deadline:
            raise GraphTimeout(f"not wired within {timeout_s} s: " + ", ".join(
                f"{t} ({p} -> {s})" for t, p, s in missing))
        time.sleep(0.05)


def wait_for_subscriber(node, graph: Graph, subscriber: str, timeout_s: float = 15.0) -> None:
    """Block until node ``subscriber`` (the recorder) subscribes to every topic that has
    a publisher, so that it hears the turn's first message."""
    deadline = time.monotonic() + timeout_s
    while True:
        graph.check()
        missing = []
        for topic, _types in node.get_topic_names_and_types():
            if not [p for p in node.get_publishers_info_by_topic(topic)
                    if p.node_name != subscriber]:
                continue
            if subscriber not in {s.node_name for s in node.get_subscriptions_info_by_topic(topic)}:
                missing.append(topic)
        if not missing:
            return
        if time.monotonic() > deadline:
            raise GraphTimeout(f"{subscriber} did not subscribe within {timeout_s} s to: "
                               + ", ".join(sorted(missing)))
        time.sleep(0.05)


def wait_for_last_markers(executor, graph: Graph, drawn_ns: list, end_ns: int,
                          period_ns: int, timeout_s: float = 30.0) -> bool:
    """Spin until the markers node has drawn the last array of a turn that ended at
    ``end_ns`` (``drawn_ns``: the stamps heard so far); False after ``timeout_s``.

    Nothing in the lockstep loop waits for that node, so under load it lags the plant,
    and stopping the graph at the result would cut the recording's last arrays. It draws
    on the first pattern at or after its last array + ``period_ns``, and the plant reports
    the pattern held at the end instant too: the last stamp s has s >= end or s + period
    > end."""
    deadline = time.monotonic() + timeout_s
    while not drawn_ns or (drawn_ns[-1] < end_ns and drawn_ns[-1] + period_ns <= end_ns):
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)
        graph.check()
    return True


def wait_for_statuses(executor, graph: Graph, statuses: dict, names, timeout_s: float = 3.0
                      ) -> dict:
    """Spin until each of ``names`` has a /diagnostics status heard from now on (each node
    reports at least once a wall second); ``statuses``: ``{name: (wall time heard,
    DiagnosticStatus)}``, kept by the caller's subscription. Returns ``{name: status}``
    of every status heard."""
    since = time.monotonic()
    deadline = since + timeout_s
    while time.monotonic() < deadline and not all(
            statuses.get(n, (0.0,))[0] > since for n in names):
        executor.spin_once(timeout_sec=0.05)
        graph.check()
    return {n: st for n, (_heard, st) in sorted(statuses.items())}


def _catch_stop_signals() -> list:
    """SIGINT and SIGTERM append to the returned list instead of killing this process."""
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    return stop


def run_until_signal(graph: Graph, stop: list, poll_s: float = 0.2) -> int:
    """Run a started graph until a signal lands in ``stop`` (exit 0) or a node dies (exit 1)."""
    try:
        while not stop:
            graph.check()
            time.sleep(poll_s)
    except NodeDied as exc:
        print(f"launch: {exc}", file=sys.stderr)
        graph.stop()
        return 1
    codes = graph.stop()
    bad = {n: c for n, c in codes.items() if c not in (0, -signal.SIGINT)}
    if bad:
        print(f"launch: nodes exited abnormally on shutdown: {bad}", file=sys.stderr)
        return 1
    return 0


def main(argv=None) -> int:
    from sail_tools.cli import ArgumentParser, fail

    parser = ArgumentParser(prog="launch", description=__doc__.split("\n\n")[0])
    parser.add_argument("launch_file", nargs="?", default=None,
                        help="FILE.launch.yaml in ros2 launch's YAML frontend (default: the "
                        "installed share/sail_bringup/launch/sail.launch.yaml)")
    parser.add_argument("arguments", nargs="*", metavar="NAME:=VALUE",
                        help="launch arguments of the file")
    parser.add_argument("--log-dir", default=None, help="write each node's output here")
    parser.add_argument("--timeout", type=float, default=20.0,
                        help="seconds to wait for the graph to come up")
    args = parser.parse_args(argv)
    if not 0.0 < args.timeout <= 3600.0:
        parser.error(f"--timeout = {args.timeout}: must be in (0, 3600] s")
    from .launch_file import LaunchFileError, load_launch_file, parse_launch_arguments
    from .paths import launch_file

    if args.launch_file and ":=" in args.launch_file:
        args.arguments.insert(0, args.launch_file)
        args.launch_file = None
    try:
        specs = load_launch_file(args.launch_file or launch_file(),
                                 parse_launch_arguments(args.arguments))
    except LaunchFileError as exc:
        fail(parser.prog, exc)
    if not specs:
        fail(parser.prog, "the launch file starts no node with these arguments")
    stop = _catch_stop_signals()  # before any child exists, so no signal is missed
    graph = Graph(specs, log_dir=args.log_dir).start()
    try:
        graph.wait_until_up(args.timeout, stop=lambda: bool(stop))
    except (NodeDied, GraphTimeout) as exc:
        print(f"launch: {exc}", file=sys.stderr)
        graph.stop()
        return 1
    if not stop:
        print(f"launch: graph up: {', '.join(s.key for s in specs)}", file=sys.stderr)
    return run_until_signal(graph, stop)


if __name__ == "__main__":
    sys.exit(main())
