"""The FMI 2.0 layer never crashes its host either: every fmi2 function FMPy binds, called
through its raw ctypes bindings in every state of both interfaces, twice, after
`fmi2FreeInstance` (twice), and with a null, a foreign and a forged handle, returns a status
(never fmi2Fatal), logs a line through the host's fmi2CallbackLogger for every fmi2Error, and
after free or with a handle that is not an instance returns fmi2Error without touching
memory. The same checks as test_ffi_states.py makes of FMI 3.0, through its functions."""

import ctypes
import pathlib

import fmpy
import fmpy.fmi2
import pytest
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.logging import addLoggerProxy

from test_ffi_states import OK, every_function_in_every_mode, freed_twice_and_not_instances

# Functions that make or free an instance, or take none, are exercised on their own below.
LIFECYCLE = {"fmi2Instantiate", "fmi2FreeInstance", "fmi2GetVersion", "fmi2GetTypesPlatform"}


class Host:
    """The FMI 2.0 FMU loaded by FMPy, its raw functions and a logger that keeps every line."""

    def __init__(self, fmu_path, cls):
        md = fmpy.read_model_description(fmu_path)
        self.md = md
        interface = md.coSimulation if cls is FMU2Slave else md.modelExchange
        self.kind = 1 if cls is FMU2Slave else 0
        self.fmu = cls(guid=md.guid, unzipDirectory=fmpy.extract(fmu_path),
                       modelIdentifier=interface.modelIdentifier)
        self.messages = []
        self.callbacks = fmpy.fmi2.fmi2CallbackFunctions()
        self.callbacks.logger = fmpy.fmi2.fmi2CallbackLoggerTYPE(
            lambda env, name, status, category, message: self.messages.append(
                (status, message.decode())))
        self.callbacks.allocateMemory = fmpy.fmi2.fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.callbacks.freeMemory = fmpy.fmi2.fmi2CallbackFreeMemoryTYPE(fmpy.free)
        addLoggerProxy(ctypes.byref(self.callbacks))
        self.functions = self.fmu._functions

    def instantiate(self):
        resources = pathlib.Path(self.fmu.unzipDirectory, "resources").as_uri().encode()
        handle = self.functions["fmi2Instantiate"](
            b"robust", self.kind, self.md.guid.encode(), resources,
            ctypes.byref(self.callbacks), False, True)
        assert handle, self.messages
        return handle

    def usable(self, handle):
        """The instance still answers: its rod position (an output it evaluates) is finite."""
        rod = next(v.valueReference for v in self.md.modelVariables if v.name == "rod_position")
        value = (ctypes.c_double * 1)(float("nan"))
        status = self.functions["fmi2GetReal"](handle, (ctypes.c_uint * 1)(rod), 1, value)
        return status == OK and value[0] == value[0]


def states(host):
    """(name, steps that bring a fresh instance there) for every state of the interface."""
    f = host.functions
    setup = lambda h: f["fmi2SetupExperiment"](h, 0, 0.0, 0.0, 0, 0.0)
    enter = lambda h: f["fmi2EnterInitializationMode"](h)
    leave = lambda h: f["fmi2ExitInitializationMode"](h)
    terminate = lambda h: f["fmi2Terminate"](h)
    if host.kind == 1:
        return [("instantiated", []), ("initializationMode", [setup, enter]),
                ("slaveInitialized", [setup, enter, leave]),
                ("terminated", [setup, enter, leave, terminate])]
    return [("instantiated", []), ("initializationMode", [setup, enter]),
            ("eventMode", [setup, enter, leave]),
            ("continuousTimeMode",
             [setup, enter, leave, lambda h: f["fmi2EnterContinuousTimeMode"](h)]),
            ("terminated", [setup, enter, leave, terminate])]


def exercised(host):
    return sorted(n for n in host.functions if n not in LIFECYCLE)


@pytest.mark.parametrize("cls", [FMU2Slave, FMU2Model], ids=["CoSimulation", "ModelExchange"])
def test_every_fmi2_function_in_every_state_twice_and_after_free(fmu2_path, cls):
    host = Host(fmu2_path, cls)
    names = exercised(host)
    assert len(names) >= 30, names
    calls, problems = every_function_in_every_mode(host, names, states(host), host.usable,
                                                   "fmi2FreeInstance")
    assert not problems, "\n".join(problems)
    print(f"\n{cls.__name__}: {calls['in a mode']} calls of {len(names)} fmi2 functions in "
          f"every state, {calls['after free']} after free: no crash, every fmi2Error logged")


@pytest.mark.parametrize("cls", [FMU2Slave, FMU2Model], ids=["CoSimulation", "ModelExchange"])
def test_fmi2_free_twice_and_handles_that_are_not_instances(fmu2_path, cls):
    host = Host(fmu2_path, cls)
    calls = freed_twice_and_not_instances(host, exercised(host), host.usable,
                                          "fmi2FreeInstance")
    print(f"\n{cls.__name__}: {calls} calls with null, foreign and forged handles: fmi2Error")


def test_fmi2_instantiation_with_bad_arguments_is_null_with_a_log_line(fmu2_path):
    host = Host(fmu2_path, FMU2Slave)
    f = host.functions
    assert f["fmi2GetVersion"]() == b"2.0"
    assert f["fmi2GetTypesPlatform"]() == b"default"
    resources = pathlib.Path(host.fmu.unzipDirectory, "resources").as_uri().encode()
    guid = host.md.guid.encode()
    for name, kind, token, location, says in [
        ("type", 2, guid, resources, "fmuType = 2"),
        ("token", 1, b"{another FMU}", resources, "does not match"),
        ("scheme", 1, guid, b"http://example.org/resources", "fmuResourceLocation"),
        ("no resources", 1, guid, None, "no resource path given"),
    ]:
        handle = f["fmi2Instantiate"](b"robust", kind, token, location,
                                      ctypes.byref(host.callbacks), False, True)
        assert not handle, name
        assert says in host.messages[-1][1], (name, host.messages[-1])
    # Without callbacks nothing can be logged: no instance, and no crash.
    assert not f["fmi2Instantiate"](b"robust", 1, guid, resources, None, False, True)
