"""Crash isolation: one FMU instance in a child process, behind the `fmi.Slave` interface.

`IsolatedSlave` is what the master gets for an instance with `isolation =
"process"` (or under `flapcosim run --isolate`).  Its child
(`python -m flapcosim.cosim.isolation`) drives an ordinary `fmi.Slave`, so every FMI
call and its error messages are the in-process ones.  A segfault, abort or
os._exit in the FMU ends only the child, and a call that does not return
within `call_timeout` seconds gets the child killed; either way the master
gets a SimulationError naming the instance, the FMI call and the time, and
keeps the rows computed so far.

fmpy's remoting does not fit: it serves Windows FMUs to Linux through wine (and
the reverse) over TCP, one round trip per FMI call, and has no call timeout.

Per macro step the master calls set inputs, doStep and get outputs on each
slave, seven FMI calls on the paper system.  To keep that cheap the proxy
batches: writes of input ports and the doStep are held until the next read,
whose request carries them and a read of every port the master reads, so a
step costs one round trip per slave, even for a slave whose outputs depend on
the inputs it is given again after its step.  The master and its instance
processes share one core for the life of the instances (affinity.py).
Requests and replies are frames over two pipes (isolation_wire.py): those
of a macro step in a fixed binary layout, the values as raw doubles; the rare
others pickled.  The child records the index of the call it is in, within the
current batch, in a shared word (a memfd), so that the master can name the
call that crashed or hung.
"""

from __future__ import annotations

import mmap
import os
import pickle
import signal
import subprocess
import sys

import numpy as np

from . import isolation_wire as wire
from ..affinity import one_core
from ..errors import FlapcosimError, SimulationError

class IsolatedSlave:
    """An FMU instance of any kind running in a child process; the slave interface (base.Slave)."""

    def __init__(self, name: str, info, log=None, call_timeout: float | None = None, options: dict | None = None):
        self.name = name
        self.info = info
        self.time = None
        self._log = log
        self._timeout = call_timeout
        self._pending: list[tuple] = []  # input writes and a doStep held until the next request
        self._step_held = False  # a doStep is among them
        self._epoch = 0  # bumped by every write and call: cached port values are valid within one epoch
        self._inputs_epoch = 0  # bumped by calls that may change inputs other than through the ports
        self._read_ports: dict[int, _Port] = {}  # ports the master reads: each request that reads gets them all
        self._n_ports = 0
        self._dead: str | None = None  # why the child is gone
        self._proc = None
        self._req = self._rep = -1
        one_core.take()  # before the process starts: it inherits the core
        self._pinned = True
        try:
            self._start(info, log is not None, options)
        except BaseException:
            self._kill()
            self._unpin()
            raise

    def _start(self, info, logging: bool, options: dict | None = None) -> None:
        req_r, self._req = os.pipe()
        self._rep, rep_w = os.pipe()
        shm = os.memfd_create("flapcosim-isolation")
        try:
            os.ftruncate(shm, wire.INDEX.size)
            self._index = mmap.mmap(shm, wire.INDEX.size)
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "flapcosim.cosim.slaves.isolation", str(req_r), str(rep_w), str(shm), str(os.getpid())],
                stdin=subprocess.DEVNULL, pass_fds=(req_r, rep_w, shm))
        finally:
            for fd in (req_r, rep_w, shm):
                os.close(fd)
        # the child's own start (Python, numpy, fmpy) is not an FMI call: no call_timeout for it
        if wire.read_frame(self._rep) is None:  # "ready"
            self._dead = f"its process died {self._exit_status()}"
            raise SimulationError(f"instance '{self.name}': {wire.fmi_name(('instantiate',), info)}: the FMU's"
                                  f" process died on start "
                                  f"{self._exit_status()}")
        self._request([("instantiate", self.name, str(info.path), logging, info.interface, options)])

    # -- the round trip ------------------------------------------------------------
    def _request(self, ops: list[tuple]) -> tuple[list | None, bytes]:
        """Send what is held and `ops`: the results of a pickled batch (None for a binary one), and
        the doubles its port reads got, in their order."""
        if self._pending:
            ops = self._pending + ops
            self._pending = []
        self._step_held = False
        if self._dead:
            call = next((op for op in ops if op[0] == "step"), ops[-1])  # a held step, or what was asked
            raise SimulationError(f"instance '{self.name}': {wire.fmi_name(call, self.info)}: {self._dead}",
                                  self.time)
        wire.INDEX.pack_into(self._index, 0, -1)
        try:
            binary = wire.binary(ops)
            if binary is None:
                wire.write_frame(self._req, pickle.dumps(ops, pickle.HIGHEST_PROTOCOL))
            else:
                wire.write_frame(self._req, binary, wire.BINARY)
            frame = wire.read_frame(self._rep, self._timeout)
        except TimeoutError:
            call = self._current_call(ops)
            self._kill()
            self._dead = f"its process was killed after {call} timed out"
            raise SimulationError(f"instance '{self.name}': {call} did not return within {self._timeout:g} s"
                                  f" (call_timeout){self._at()}; its process was killed", self.time) from None
        except BrokenPipeError:
            frame = None
        except BaseException:  # e.g. KeyboardInterrupt mid-call: a reply may still come, so end the child
            self._kill()
            self._dead = "its process was ended when the master was interrupted"
            raise
        if frame is None:
            call, status = self._current_call(ops), self._exit_status()
            self._dead = f"its process died {status}"
            raise SimulationError(f"instance '{self.name}': {call}: the FMU's process died {status}{self._at()}",
                                  self.time)
        form, data = frame
        if form == wire.BINARY:
            return None, data
        status, payload, logs, got = pickle.loads(data)
        for record in logs:
            self._log(*record)
        if status == "ok":
            return payload, got
        cls_module, cls_name, message, attrs = payload
        cls = getattr(sys.modules.get(cls_module), cls_name, None)
        if not (isinstance(cls, type) and issubclass(cls, FlapcosimError)):
            raise SimulationError(message, self.time)
        err = cls.__new__(cls)
        Exception.__init__(err, message)
        err.__dict__.update(attrs)
        raise err

    def _current_call(self, ops: list[tuple]) -> str:
        i = wire.INDEX.unpack_from(self._index, 0)[0]
        return wire.fmi_name(ops[i] if 0 <= i < len(ops) else ops[-1], self.info)

    def _at(self) -> str:
        return "" if self.time is None else f" at t={self.time:.9g} s"

    def _exit_status(self) -> str:
        code = self._proc.wait()
        if code < 0:
            try:
                return f"(signal {signal.Signals(-code).name})"
            except ValueError:
                return f"(signal {-code})"
        return f"(exit code {code})"

    def _unpin(self):
        if self._pinned:
            self._pinned = False
            one_core.give_back()

    def _kill(self):
        if self._proc is not None and self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        self._close()

    def _close(self):
        for fd in (self._req, self._rep):
            if fd >= 0:
                os.close(fd)
        self._req = self._rep = -1

    def _call(self, name: str, *args):
        self._epoch += 1  # any call may change outputs: read them afresh
        if name in ("set_value", "reset", "set_state"):
            self._inputs_epoch += 1
        return self._request([("call", name, args)])[0][-1]

    # -- life cycle ----------------------------------------------------------------
    def setup_experiment(self, start: float, stop: float | None):
        self.time = start
        self._call("setup_experiment", start, stop)

    def free(self):
        """Free the instance and end the child; after a crash or a timeout there is nothing to free."""
        if self._proc is None:
            return
        if not self._dead:
            try:
                self._pending = []
                self._call("free")
            except SimulationError:
                pass  # the child died freeing: nothing is left to free
        self._dead = self._dead or "it was freed"
        self._close()  # the child ends at the end of its input
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        self._proc = None
        self._unpin()

    # -- hot path ------------------------------------------------------------------
    def real_port(self, vrs: list[int], buffer: np.ndarray) -> "_Port":
        if buffer.dtype != np.float64 or not buffer.flags.c_contiguous or len(buffer) != len(vrs):
            raise ValueError("RealPort needs a contiguous float64 buffer of one value per variable")
        port = _Port(self, self._n_ports, buffer)
        self._n_ports += 1
        self._pending.append(("port", port.id, list(vrs)))
        return port

    def do_step(self, t: float, h: float):
        """Held, like the input writes, for the next request: the read of the outputs that follows
        (algorithm.py reads every slave's outputs within the macro step it steps) takes the step
        with it, and a feed-through slave's new inputs too, so that a slave costs one round trip
        per step.  A slave whose outputs the master does not read steps at once."""
        if self._step_held:
            self._fetch()  # one step at a time: its failure belongs to its own macro step
        self.time = t
        self._epoch += 1
        self._pending.append(("step", t, h))
        self._step_held = True
        if not self._read_ports:
            self._fetch()

    def _fetch(self) -> None:
        """Send what is held, with a read of every port the master reads."""
        reads = list(self._read_ports.values())
        got, offset = self._request([("get", p.id) for p in reads])[1], 0
        for port in reads:
            port.cache(got, offset)
            offset += 8 * port.n

    def __getattr__(self, name: str):
        """Every other method of the slave interface (initialisation, terminate, set_value, get_values,
        reset, the FMU state calls, statistics ...), called in the child, arguments and result
        pickled.  FMU states stay in the child: the master holds a number for each."""
        from .base import Slave

        if name.startswith("_") or not callable(getattr(Slave, name, None)):
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        return lambda *args: self._call(name, *args)


class _Port:
    """A RealPort of an isolated slave: writes are held for the next request, reads may come cached
    with the reply to the last doStep."""

    def __init__(self, slave: IsolatedSlave, id_: int, buffer: np.ndarray):
        self.slave = slave
        self.id = id_
        self.n = len(buffer)
        self.values = buffer
        self._epoch = -1  # the slave's epoch of the cached values
        self._written, self._written_epoch = None, -1  # the last values written, and the slave's inputs epoch

    def cache(self, got: bytes, offset: int):
        self.values[:] = np.frombuffer(got, np.float64, self.n, offset)
        self._epoch = self.slave._epoch

    def read(self) -> np.ndarray:
        s = self.slave
        if self.n and self._epoch != s._epoch:
            s._read_ports[self.id] = self
            s._fetch()
        return self.values

    def write(self):
        if self.n:
            s, data = self.slave, self.values.tobytes()
            if data == self._written and s._inputs_epoch == self._written_epoch:
                return  # the FMU holds these very values (a doStep keeps inputs as set): a round trip saved
            s._epoch += 1
            s._pending.append(("set", self.id, data))
            self._written, self._written_epoch = data, s._inputs_epoch


# -- the child ---------------------------------------------------------------------------------

def die_with_parent(parent: int) -> None:
    """SIGKILL this process when its parent ends (Linux prctl PR_SET_PDEATHSIG), even by SIGKILL.

    The signal comes when the thread that started this process ends: start it from one that lives
    as long as its process (the main thread)."""
    import ctypes

    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)
    if os.getppid() != parent:  # it ended before prctl took effect
        os._exit(1)


def _serve(req: int, rep: int, shm: int, parent: int) -> None:
    # Ctrl-C and a SIGTERM to the process group are the master's to handle: it stops at the step
    # and frees this instance; a dead child would make that an FMU fault.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    die_with_parent(parent)
    import fmpy.fmi2  # noqa: F401  loaded before "ready", outside the first call's call_timeout

    from .base import open_slave
    from .fmi2 import read_model

    index = mmap.mmap(shm, wire.INDEX.size)
    wire.write_frame(rep, b"")  # ready
    logs: list = []
    slave, ports, states, op = None, {}, {}, None

    def sink(*record):
        logs.append(record)

    def run_binary(batch: bytes, got: bytearray):
        """A binary batch: the ports' values go straight to and from the FMU's prepared ports."""
        nonlocal op
        i, k = 0, 0
        while i < len(batch):
            wire.INDEX.pack_into(index, 0, k)
            k += 1
            code = batch[i]
            op = (wire.KINDS[code],)  # for the message of a bug of ours
            if code == wire.STEP:
                slave.do_step(*wire.TH.unpack_from(batch, i + 1))
                i += wire.STEP_OP.size
                continue
            port = ports[wire.PORT_OP.unpack_from(batch, i)[1]]
            i += wire.PORT_OP.size
            if code == wire.SET:
                port.values[:] = np.frombuffer(batch, np.float64, port.n, i)
                port.write()
                i += 8 * port.n
            else:
                got += port.read().tobytes()

    def run(op, got: bytearray):
        nonlocal slave
        kind = op[0]
        if kind == "set":
            port = ports[op[1]]
            port.values[:] = np.frombuffer(op[2])
            port.write()
            return None
        if kind == "get":
            got += ports[op[1]].read().tobytes()
            return None
        if kind == "step":
            return slave.do_step(op[1], op[2])
        if kind == "port":
            ports[op[1]] = slave.real_port(op[2], np.zeros(len(op[2])))
            return None
        if kind == "instantiate":
            slave = open_slave(op[1], read_model(op[2], op[4]), sink if op[3] else None, op[5])
            return None
        name, args = op[1], op[2]
        if name in ("set_state", "free_state", "serialize_state"):
            args = (states[args[0]],) + args[1:]
        result = getattr(slave, name)(*args)
        if name in ("get_state", "deserialize_state"):  # the handle stays here; the master gets a number
            states[id(result)] = result
            return id(result)
        if name == "free_state":
            states.pop(op[2][0], None)
        return result

    while True:
        frame = wire.read_frame(req)
        if frame is None:  # the master freed this instance or ended
            break
        form, data = frame
        got, results = bytearray(), None
        try:
            if form == wire.BINARY:
                run_binary(data, got)
            else:
                results = []
                for i, op in enumerate(pickle.loads(data)):
                    wire.INDEX.pack_into(index, 0, i)
                    results.append(run(op, got))
            # a binary batch gets the raw doubles back, unless there are log records to forward
            reply = None if form == wire.BINARY and not logs else ("ok", results, logs, bytes(got))
        except FlapcosimError as e:
            reply = ("error", (type(e).__module__, type(e).__name__, str(e), e.__dict__), logs, b"")
        except Exception as e:  # a bug of ours here: the call fails, with its name
            message = (f"instance '{slave.name if slave else '?'}': {wire.fmi_name(op, slave.info if slave else None)}:"
                       f" {type(e).__name__}: {e}")
            reply = ("error", ("flapcosim.cosim.errors", "SimulationError", message, {"time": None}), logs, b"")
        if reply is None:
            wire.write_frame(rep, got, wire.BINARY)
        else:
            wire.write_frame(rep, pickle.dumps(reply, pickle.HIGHEST_PROTOCOL))
            logs.clear()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # no interpreter teardown: a pythonfmu FMU can crash in it


if __name__ == "__main__":
    _serve(*map(int, sys.argv[1:5]))
