"""Isolated components (``isolate: true``): the FMU runs in a worker process; the master talks to a proxy.

A segfault, ``abort()`` or ``exit()`` inside a third-party FMU then takes down only its worker: the master
reports which component died and with which signal, keeps the results recorded so far and finishes the
run normally (exit 3). A ``timeout`` on an isolated component is enforced by the proxy: a call that does
not answer in time gets its worker killed (SIGKILL) and the run ends the same way.

- The **worker** (``python -m biouuv.cosim.worker FD PARENT_PID``) loads the FMU with fmpy from the
  folder the master already extracted and checked, wraps it in a
  :class:`~biouuv.cosim.fmu.FmuInstance`, and serves FMI calls received on the socket ``FD``. It ignores
  SIGINT/SIGTERM (the master shuts it down in order) and dies with its parent (``PR_SET_PDEATHSIG``).
  Its stdout/stderr go to a temporary file whose tail is added to the failure log (``faulthandler``
  prints the Python stack there on a crash).
- The **proxy** :class:`IsolatedInstance` implements the interface the engine uses of ``FmuInstance``
  (instantiate, enter/exit initialisation, ``real_port`` get/set, ``set_value``/``get_value``,
  ``do_step``, get/set/free state, ``terminate_and_free``, ``log``, ``dead``/``fatal``).

Messages are JSON (floats written with their shortest round-trip repr, so values cross exactly and an
isolated run gives the same ``results.csv`` bytes as an in-process one; nothing received is unpickled).
To keep a macro step at one round trip, input sets are queued and sent with the next call, and the reply
to a ``do_step`` carries the values of every output port, which later ``get`` calls return until
something changes the instance. Isolation protects against crashes and hangs; it is not a sandbox
against malicious code (the worker runs with the user's rights).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import traceback
from collections.abc import Sequence
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from biouuv.cosim.fmu import FmuCallError, FmuDescription, FmuError, FmuInstance, VariableInfo
from biouuv.cosim.guards import INSTANTIATE_TIMEOUT_S

STARTUP_TIMEOUT_S = 60.0  # starting Python and loading fmpy: not covered by the component's timeout
SHUTDOWN_TIMEOUT_S = 10.0
_DEFAULT = object()


def _dumps(obj: Any) -> bytes:
    return json.dumps(obj, separators=(",", ":")).encode("utf-8")


def _signal_name(returncode: int | None) -> str | None:
    if returncode is None or returncode >= 0:
        return None
    try:
        return signal.Signals(-returncode).name
    except ValueError:
        return f"signal {-returncode}"


_SIGNAL_MEANING = {
    "SIGSEGV": "segmentation fault",
    "SIGBUS": "bus error",
    "SIGABRT": "aborted",
    "SIGFPE": "floating-point exception",
    "SIGILL": "illegal instruction",
    "SIGKILL": "killed",
}


# ---- the proxy (master side) --------------------------------------------------------------------------
class ProxyPort:
    """The proxy's :class:`~biouuv.cosim.fmu.RealPort`: sets are queued, gets answered from the step reply."""

    __slots__ = ("_cache", "_epoch", "count", "index", "name", "owner", "setter")

    def __init__(self, owner: IsolatedInstance, index: int, count: int, setter: bool):
        self.owner = owner
        self.index = index
        self.count = count
        self.setter = setter
        fmi = f"fmi{owner.description.fmi_major}"
        self.name = f"{fmi}SetReal" if setter else f"{fmi}GetReal"
        if owner.description.fmi_major == 3:
            self.name = self.name.replace("Real", "Float64")
        self._cache: list[float] | None = None
        self._epoch = -1

    def set(self, values: Sequence[float]) -> None:
        owner = self.owner
        owner._pending.append(["pset", self.index, list(values)])
        owner._epoch += 1

    def get(self) -> list[float]:
        owner = self.owner
        if self._epoch == owner._epoch and self._cache is not None:
            return self._cache
        values = owner._request(["pget", self.index], self.name)
        self._cache, self._epoch = values, owner._epoch
        return values


class IsolatedInstance:
    """An FMU instance living in a worker process (see the module docstring)."""

    def __init__(
        self,
        description: FmuDescription,
        instance_name: str,
        timeout: float | None = None,
        logging: bool = True,
        event_mode: bool = False,
    ):
        self.description = description
        self.name = instance_name
        self.event_mode = event_mode and description.fmi_major == 3 and description.has_event_mode
        self.timeout = timeout
        self.log: list[str] = []
        self.log_total = 0
        self.time: float | None = None
        self.dead = False
        self.fatal = False
        self._pending: list[list] = []
        self._epoch = 0
        self._getters: list[ProxyPort] = []
        self._closed = False
        self._output = tempfile.TemporaryFile(prefix=f"biouuv_worker_{instance_name}_")  # noqa: SIM115
        parent, child = socket.socketpair()
        env = dict(os.environ)
        package_parent = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_parent, env.get("PYTHONPATH")) if p)
        try:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "biouuv.cosim.worker", str(child.fileno()), str(os.getpid())],
                pass_fds=(child.fileno(),),
                stdin=subprocess.DEVNULL,
                stdout=self._output,
                stderr=self._output,
                env=env,
                close_fds=True,
            )
        except OSError as exc:
            parent.close()
            child.close()
            raise FmuError(f"{description.path}: cannot start a worker process for '{instance_name}' ({exc})") from exc
        child.close()
        self._conn = Connection(parent.detach())
        self._request(
            ["open", str(description.path), str(description.unzip_dir), instance_name, logging, self.event_mode],
            "loading the FMU in its worker process",
            STARTUP_TIMEOUT_S,
        )

    # ---- transport -----------------------------------------------------------------------------------
    def _request(self, op: list, function: str, timeout: Any = _DEFAULT) -> Any:
        """Send the queued sets and ``op``; return ``op``'s result or raise what the worker reports.
        ``timeout``: seconds to wait for the answer (default: the component's; None: no limit)."""
        if timeout is _DEFAULT:
            timeout = self.timeout
        if self._closed or self.fatal:
            raise FmuCallError(
                self.name,
                function,
                "fatal",
                self.time,
                self.log[-20:],
                message=f"component '{self.name}': its worker process is gone; {function} was not called",
            )
        ops, self._pending = [*self._pending, op], []
        try:
            self._conn.send_bytes(_dumps(ops))
        except (OSError, ValueError):
            self._died(function)
        if timeout is not None and not self._conn.poll(timeout):
            self._timed_out(function, float(timeout))
        try:
            reply = json.loads(self._conn.recv_bytes())
        except (EOFError, OSError):
            self._died(function)
        return self._handle(reply)

    def _handle(self, reply: list) -> Any:
        kind = reply[0]
        self._add_log(reply[-1])
        if kind == "ok":
            _, result, prefetch, _ = reply
            if prefetch is not None:
                for port, values in zip(self._getters, prefetch, strict=True):
                    port._cache, port._epoch = values, self._epoch
            return result
        if kind == "call_error":
            _, function, status, t, message, extra, dead, fatal, _ = reply
            self.dead = self.dead or dead
            self.fatal = self.fatal or fatal
            if self.fatal:  # after Fatal no call at all: the worker goes with the instance
                self.kill()
            raise FmuCallError(self.name, function, status, t, self.log[-20:], message=message, extra=extra)
        if kind == "fmu_error":
            raise FmuError(reply[1])
        raise FmuError(f"the worker process of component '{self.name}' failed: {reply[1]}\n{reply[2]}")

    def _add_log(self, lines: list[str]) -> None:
        if lines:
            self.log.extend(lines)
            self.log_total += len(lines)
            del self.log[:-200]

    def note(self, line: str) -> None:
        self._add_log([line])

    def _output_tail(self, lines: int = 30) -> list[str]:
        try:
            self._output.flush()
            self._output.seek(0)
            text = self._output.read().decode("utf-8", "replace")
        except (OSError, ValueError):
            return []
        return [f"[worker] {line}" for line in text.splitlines()[-lines:] if line.strip()]

    def _died(self, function: str) -> None:
        try:
            code = self.process.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.process.kill()
            code = self.process.wait()
        self._closed = True
        self.dead = self.fatal = True
        sig = _signal_name(code)
        how = f"killed by {sig} ({_SIGNAL_MEANING.get(sig, 'signal')})" if sig else f"exited with code {code}"
        at = f" at t = {self.time:.9g} s" if self.time is not None else ""
        log = self._output_tail() or self.log[-20:]
        raise FmuCallError(
            self.name,
            function,
            "crashed",
            self.time,
            log,
            message=f"component '{self.name}': its worker process was {how} during {function}{at}",
            extra={"isolated": True, "signal": sig, "exit_code": code},
        )

    def _timed_out(self, function: str, timeout: float) -> None:
        self.kill()
        self.dead = self.fatal = True
        at = f" at t = {self.time:.9g} s" if self.time is not None else ""
        raise FmuCallError(
            self.name,
            function,
            "timeout",
            self.time,
            self._output_tail() or self.log[-20:],
            message=(
                f"component '{self.name}': {function} did not return within {timeout:g} s{at} "
                "(timeout); its worker process was killed"
            ),
            extra={"isolated": True, "timeout": timeout},
        )

    def kill(self) -> None:
        """Kill the worker now (after Fatal, on a timeout, or when the master has to exit at once)."""
        self._closed = True
        if self.process.poll() is None:
            with contextlib.suppress(OSError):
                self.process.kill()
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(timeout=5.0)

    # ---- the FmuInstance interface -------------------------------------------------------------------
    @property
    def _fmi(self) -> str:
        return f"fmi{self.description.fmi_major}"

    def instantiate(self) -> None:
        timeout = None if self.timeout is None else max(self.timeout, INSTANTIATE_TIMEOUT_S)
        self._request(["instantiate"], f"{self._fmi}Instantiate", timeout)

    def enter_initialization(self, start: float, stop: float | None, tolerance: float | None = None) -> None:
        self.time = start
        self._epoch += 1
        self._request(["enter", start, stop, tolerance], f"{self._fmi}EnterInitializationMode")

    def exit_initialization(self) -> None:
        self._epoch += 1
        self._request(["exit_init"], f"{self._fmi}ExitInitializationMode")

    def enter_event_mode(self) -> None:
        self._epoch += 1
        self._request(["enter_event"], "fmi3EnterEventMode")

    def update_discrete_states(self) -> str | None:
        self._epoch += 1
        return self._request(["update_discrete"], "fmi3UpdateDiscreteStates")

    def enter_step_mode(self) -> None:
        self._epoch += 1
        self._request(["enter_step"], "fmi3EnterStepMode")

    def leave_event_mode(self) -> str | None:
        self._epoch += 1
        return self._request(["leave_event"], "fmi3UpdateDiscreteStates/EnterStepMode")

    def do_step(self, t: float, h: float) -> str | None:
        self._epoch += 1
        self.time = t
        request = self._request(["step", t, h], f"{self._fmi}DoStep")
        self.time = t + h
        return request

    def real_port(self, value_references: Sequence[int], setter: bool) -> ProxyPort:
        index = self._request(["port", list(value_references), setter], "creating a port")
        port = ProxyPort(self, index, len(value_references), setter)
        if not setter:
            self._getters.append(port)
        return port

    def set_value(self, var: VariableInfo, value: Any) -> None:
        self._epoch += 1
        self._request(["set", var.name, value], f"{self._fmi}Set{var.type}")

    def get_value(self, var: VariableInfo) -> Any:
        return self._request(["get", var.name], f"{self._fmi}Get{var.type}")

    def get_state(self) -> int:
        return self._request(["gstate"], f"{self._fmi}GetFMUstate")

    def set_state(self, state: int) -> None:
        self._epoch += 1
        self._request(["sstate", state], f"{self._fmi}SetFMUstate")

    def free_state(self, state: int) -> None:
        self._request(["fstate", state], f"{self._fmi}FreeFMUstate")

    def terminate_and_free(self) -> None:
        """Terminate and free the instance in the worker, then end the worker; never raises."""
        if not self._closed:
            try:
                self._pending = []
                self._request(["free"], f"{self._fmi}Terminate", self.timeout or SHUTDOWN_TIMEOUT_S)
                self._request(["exit"], "exit", SHUTDOWN_TIMEOUT_S)
            except (FmuCallError, FmuError) as exc:
                self.note(f"[free] {exc}")
        self._closed = True
        try:
            self.process.wait(timeout=SHUTDOWN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.kill()
        with contextlib.suppress(OSError):
            self._conn.close()
        with contextlib.suppress(OSError):
            self._output.close()


# ---- the worker (child side) --------------------------------------------------------------------------
class _Server:
    def __init__(self, conn: Connection):
        self.conn = conn
        self.inst: FmuInstance | None = None
        self.ports: list[Any] = []
        self.getters: list[Any] = []
        self.states: dict[int, Any] = {}
        self.next_state = 0
        self.sent = 0

    def new_log(self) -> list[str]:
        inst = self.inst
        if inst is None:
            return []
        count = min(inst.log_total - self.sent, len(inst.log))
        self.sent = inst.log_total
        return inst.log[len(inst.log) - count :] if count > 0 else []

    def run(self) -> None:
        while True:
            try:
                ops = json.loads(self.conn.recv_bytes())
            except (EOFError, OSError):
                return
            result: Any = None
            prefetch = None
            try:
                for op in ops:
                    result, prefetch = self.dispatch(op)
                reply: list = ["ok", result, prefetch, self.new_log()]
            except FmuCallError as exc:
                inst = self.inst
                reply = [
                    "call_error",
                    exc.function,
                    exc.status,
                    exc.time,
                    str(exc),
                    exc.extra,
                    bool(inst and inst.dead),
                    bool(inst and inst.fatal),
                    self.new_log(),
                ]
            except FmuError as exc:
                reply = ["fmu_error", str(exc), self.new_log()]
            except Exception as exc:
                reply = ["internal", f"{type(exc).__name__}: {exc}", traceback.format_exc(), self.new_log()]
            self.conn.send_bytes(_dumps(reply))
            if ops and ops[-1][0] == "exit":
                return

    def dispatch(self, op: list) -> tuple[Any, Any]:
        name = op[0]
        if name == "open":
            _, path, unzip_dir, instance_name, logging, event_mode = op
            description = FmuDescription.from_directory(Path(path), Path(unzip_dir))
            self.inst = inst = FmuInstance(description, instance_name, logging=logging, event_mode=event_mode)
            record = inst._record_log

            def record_and_echo(status: int, category: bytes | None, message: bytes | None) -> None:
                record(status, category, message)  # echoed at once: a crash right after still shows it
                print(f"[log] {inst.log[-1]}", file=sys.stderr, flush=True)

            inst._record_log = record_and_echo  # type: ignore[method-assign]
            return None, None
        if name == "exit":
            return None, None
        inst = self.inst
        if inst is None:
            raise FmuError("the worker has no FMU loaded")
        if name == "pset":
            self.ports[op[1]].set(op[2])
            return None, None
        if name == "pget":
            return self.ports[op[1]].get(), None
        if name == "step":
            request = inst.do_step(op[1], op[2])
            return request, [port.get() for port in self.getters]
        if name == "instantiate":
            inst.instantiate()
        elif name == "enter":
            inst.enter_initialization(op[1], op[2], op[3])
        elif name == "exit_init":
            inst.exit_initialization()
        elif name == "enter_event":
            inst.enter_event_mode()
        elif name == "leave_event":
            return inst.leave_event_mode(), None
        elif name == "update_discrete":
            return inst.update_discrete_states(), None
        elif name == "enter_step":
            inst.enter_step_mode()
        elif name == "port":
            port = inst.real_port(op[1], op[2])
            self.ports.append(port)
            if not op[2]:
                self.getters.append(port)
            return len(self.ports) - 1, None
        elif name == "set":
            inst.set_value(inst.description.variables[op[1]], op[2])
        elif name == "get":
            return inst.get_value(inst.description.variables[op[1]]), None
        elif name == "gstate":
            self.next_state += 1
            self.states[self.next_state] = inst.get_state()
            return self.next_state, None
        elif name == "sstate":
            inst.set_state(self.states[op[1]])
        elif name == "fstate":
            inst.free_state(self.states.pop(op[1]))
        elif name == "free":
            inst.terminate_and_free()
        else:
            raise ValueError(f"unknown request {name!r}")
        return None, None


def _die_with_parent(parent_pid: int) -> None:
    """Linux: be killed when the master dies, even if this process is stuck inside the FMU."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        return
    if os.getppid() != parent_pid:  # the master died before prctl took effect
        os._exit(1)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    fd, parent_pid = int(argv[0]), int(argv[1])
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole process group: the master
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # decides, and shuts the worker down in order
    _die_with_parent(parent_pid)
    import faulthandler

    faulthandler.enable()
    server = _Server(Connection(fd))
    try:
        server.run()
    finally:
        inst = server.inst
        if inst is not None and getattr(inst.fmu, "component", None) is not None:
            inst.terminate_and_free()  # the master went away without freeing: be tidy
    return 0


if __name__ == "__main__":  # pragma: no cover - run as a separate process
    sys.exit(main())
