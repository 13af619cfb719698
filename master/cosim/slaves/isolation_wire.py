"""The wire between the master and an isolated instance's process (isolation.py): frames over a pipe,
the binary layout of a batch of port writes, steps and port reads, and the FMI names of a batch's ops.

A frame is a header (the payload's length, and its form) and the payload: pickled, or binary.  A
macro step's requests hold port writes, steps and port reads: they go binary, a code per op and the
values as raw doubles, and so do their replies (the doubles read, in the order of the reads) when
the instance has no log records to forward.  A request with any other op (instantiation, the calls
of the set-up, values by name, the FMU state calls) and every other reply (an error, log records)
is pickled.
"""

from __future__ import annotations

import os
import select
import struct

HEADER = struct.Struct("<IB")  # payload length, and its form: PICKLED or BINARY
PICKLED, BINARY = 0, 1
INDEX = struct.Struct("<i")  # the shared word: index of the call the child is in, in its batch
# a binary batch is a run of ops: a code (B); then a port number (I) and, to write it, its values as doubles;
# or, for a step, t and h (dd)
SET, GET, STEP = 0, 1, 2
KINDS = ("set", "get", "step")  # the ops' kinds in a pickled batch, by code
PORT_OP = struct.Struct("<BI")
STEP_OP = struct.Struct("<Bdd")
TH = struct.Struct("<dd")
FMI_NAMES = {
    "instantiate": "fmi2Instantiate", "setup_experiment": "fmi2SetupExperiment",
    "enter_initialization_mode": "fmi2EnterInitializationMode",
    "exit_initialization_mode": "fmi2ExitInitializationMode", "terminate": "fmi2Terminate",
    "free": "fmi2FreeInstance", "reset": "fmi2Reset", "get_state": "fmi2GetFMUstate",
    "set_state": "fmi2SetFMUstate", "free_state": "fmi2FreeFMUstate",
    "serialize_state": "fmi2SerializeFMUstate", "deserialize_state": "fmi2DeSerializeFMUstate",
}
FMI3_NAMES = {  # FMI 3.0 has no fmi3SetupExperiment: its times go with fmi3EnterInitializationMode
    "instantiate": "fmi3InstantiateCoSimulation", "setup_experiment": "fmi3EnterInitializationMode",
    "enter_initialization_mode": "fmi3EnterInitializationMode",
    "exit_initialization_mode": "fmi3ExitInitializationMode", "terminate": "fmi3Terminate",
    "free": "fmi3FreeInstance", "reset": "fmi3Reset", "get_state": "fmi3GetFMUState",
    "set_state": "fmi3SetFMUState", "free_state": "fmi3FreeFMUState",
    "serialize_state": "fmi3SerializeFMUState", "deserialize_state": "fmi3DeserializeFMUState",
}


def fmi_name(op: tuple, info=None) -> str:
    """The FMI function an operation of a batch calls, for messages: of FMI 2.0 or 3.0, co-simulation or
    Model Exchange, as `info` (the instance's ModelInfo) says; FMI 2.0 co-simulation without it."""
    fmi3 = info is not None and info.fmi_version == "3.0"
    me = info is not None and info.interface == "me"
    p = "fmi3" if fmi3 else "fmi2"
    kind = op[0]
    if kind == "step":
        if me:  # the master's integrator calls the FMU many times in a step: name the integration
            return f"the integration step ({p}{'GetContinuousStateDerivatives' if fmi3 else 'GetDerivatives'}, ...)"
        return f"{p}DoStep"
    if kind in ("set", "get"):
        return f"{p}{kind.capitalize()}{'Float64' if fmi3 else 'Real'}"
    if kind == "instantiate" or (kind == "call" and op[1] == "instantiate"):
        return "fmi3InstantiateModelExchange" if fmi3 and me else (FMI3_NAMES if fmi3 else FMI_NAMES)["instantiate"]
    names = FMI3_NAMES if fmi3 else FMI_NAMES
    if kind == "call":
        name, args = op[1], op[2]
        if name in ("set_value", "get_values"):
            verb = "Set" if name == "set_value" else "Get"
            if fmi3:
                return f"fmi3{verb}{_fmi3_type(name, args, info)}"
            type_ = args[0].type if name == "set_value" else args[0]
            return f"fmi2{verb}{'Integer' if type_ == 'Enumeration' else type_}"
        return names.get(name, name)
    return names.get(kind, kind)


def _fmi3_type(name: str, args: tuple, info) -> str:
    """The FMI 3.0 type of the variable a set_value or get_values call names (its getter's type)."""
    from .fmi3 import _GETTERS

    if name == "set_value":
        return _GETTERS.get(args[0].fmi_type, args[0].fmi_type)
    by_vr = {v.vr: v for v in info.variables.values() if v.type == args[0]}
    v = by_vr.get(args[1][0]) if args[1] else None
    return _GETTERS.get(v.fmi_type, v.fmi_type) if v is not None else {"Real": "Float64", "Integer": "Int32"}.get(
        args[0], args[0])


def read_frame(fd: int, timeout: float | None = None) -> tuple[int, bytes] | None:
    """One frame from `fd`, as (form, payload); None at end of file; TimeoutError if nothing arrives
    in `timeout` s (no select without one: the read blocks).

    Requests and replies alternate, so the pipe holds at most one frame: one read usually gets it whole.
    """
    data = b""
    while len(data) < HEADER.size or len(data) < HEADER.size + HEADER.unpack_from(data)[0]:
        if timeout is not None and not select.select([fd], [], [], timeout)[0]:
            raise TimeoutError
        chunk = os.read(fd, 1 << 16)
        if not chunk:
            return None
        data += chunk
    return data[HEADER.size - 1], data[HEADER.size:]


def write_frame(fd: int, payload: bytes, form: int = PICKLED) -> None:
    view = memoryview(HEADER.pack(len(payload), form) + payload)
    while view:
        view = view[os.write(fd, view):]


def binary(ops: list[tuple]) -> bytes | None:
    """The binary form of a batch of port writes, steps and port reads; None if it holds another op."""
    parts = []
    for op in ops:
        kind = op[0]
        if kind == "set":
            parts += (PORT_OP.pack(SET, op[1]), op[2])
        elif kind == "step":
            parts.append(STEP_OP.pack(STEP, op[1], op[2]))
        elif kind == "get":
            parts.append(PORT_OP.pack(GET, op[1]))
        else:
            return None
    return b"".join(parts)
