"""The FMU never crashes its host: every exported function, called through FMPy's raw
ctypes bindings in every mode of both interfaces, twice, after `fmi3FreeInstance` (twice),
and with a null, a foreign and a forged handle, returns a status (never fmi3Fatal), logs a
line for every fmi3Error, and after free or with a handle that is not an instance returns
fmi3Error without touching memory.

The number of calls per class is written to docs/robustness.md (the section between the
FFI markers) with EMA_WRITE_DOCS=1; without it the test fails when the section is stale.
"""

import ctypes
import os
from pathlib import Path

import fmpy
import pytest
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3LogMessageCallback

ROOT = Path(__file__).resolve().parents[4]
OK, WARNING, ERROR, FATAL = 0, 1, 3, 4
# Functions that make or free an instance are exercised on their own below.
LIFECYCLE = {"fmi3InstantiateModelExchange", "fmi3InstantiateCoSimulation",
             "fmi3InstantiateScheduledExecution", "fmi3FreeInstance", "fmi3GetVersion"}
# A handle with this library's tag that it never issued, a real address of the host, null.
FORGED = 0x0E3A << 48 | 0xFFFF_FFFF
BEGIN = "<!-- BEGIN GENERATED FFI (crates/ema-fmi/tests/python/test_ffi_states.py) -->"
END = "<!-- END GENERATED FFI -->"


class Host:
    """One FMU binary loaded by FMPy, its raw functions and a logger that keeps every line."""

    def __init__(self, fmu_path, cls):
        md = fmpy.read_model_description(fmu_path)
        self.md = md
        interface = md.coSimulation if cls is FMU3Slave else md.modelExchange
        self.fmu = cls(guid=md.guid, unzipDirectory=fmpy.extract(fmu_path),
                       modelIdentifier=interface.modelIdentifier)
        self.messages = []
        self.logger = fmi3LogMessageCallback(
            lambda env, status, category, message: self.messages.append(
                (status, message.decode())))
        self.functions = self.fmu._functions

    def instantiate(self):
        token = self.md.instantiationToken.encode()
        resources = (os.path.join(self.fmu.unzipDirectory, "resources") + "/").encode()
        f = self.functions
        if isinstance(self.fmu, FMU3Slave):
            handle = f["fmi3InstantiateCoSimulation"](
                b"robust", token, resources, False, True, False, False, None, 0, None,
                self.logger, null(f["fmi3InstantiateCoSimulation"], 11))
        else:
            handle = f["fmi3InstantiateModelExchange"](
                b"robust", token, resources, False, True, None, self.logger)
        assert handle, self.messages
        return handle


def null(function, position):
    """A null value of the pointer or callback type of argument `position`."""
    return function.argtypes[position]()


def arguments(function, handle, keep):
    """Arguments for `function` built from its ctypes signature: the handle first, a count
    of 1, and a zeroed array of 64 elements behind every pointer (kept alive in `keep`)."""
    values = []
    for position, kind in enumerate(function.argtypes):
        if position == 0:
            values.append(handle)
        elif kind is ctypes.c_size_t:
            values.append(1)
        elif kind in (ctypes.c_double, ctypes.c_float):
            values.append(0.0)
        elif kind is ctypes.c_bool:
            values.append(False)
        elif kind is ctypes.c_char_p:
            values.append(b"")
        elif hasattr(kind, "_type_") and not isinstance(kind._type_, str):
            target = kind._type_
            if target is ctypes.c_char_p:
                array = (ctypes.c_char_p * 64)(*([b""] * 64))
            else:
                array = (target * 64)()
            keep.append(array)
            values.append(ctypes.cast(array, kind))
        elif kind is ctypes.c_void_p:
            values.append(None)
        else:
            values.append(kind())
    return values


def modes(host):
    """(name, steps that bring a fresh instance there) for every mode of the interface."""
    f = host.functions
    enter = lambda h: f["fmi3EnterInitializationMode"](h, False, 0.0, 0.0, False, 0.0)
    leave = lambda h: f["fmi3ExitInitializationMode"](h)
    if isinstance(host.fmu, FMU3Slave):
        return [("Instantiated", []), ("Initialization", [enter]),
                ("Step", [enter, leave]),
                ("Terminated", [enter, leave, lambda h: f["fmi3Terminate"](h)])]
    return [("Instantiated", []), ("Initialization", [enter]), ("Event", [enter, leave]),
            ("ContinuousTime", [enter, leave, lambda h: f["fmi3EnterContinuousTimeMode"](h)]),
            ("Terminated", [enter, leave, lambda h: f["fmi3Terminate"](h)])]


def call(host, name, handle):
    """Calls `name` on `handle`; returns its status and whether an fmi3Error was logged."""
    function = host.functions[name]
    keep = []
    before = len(host.messages)
    status = function(*arguments(function, handle, keep))
    logged = any(s == ERROR for s, _ in host.messages[before:])
    return status, logged


def exercised(host):
    return sorted(n for n in host.functions if n not in LIFECYCLE)


COUNTS = {}


def every_function_in_every_mode(host, names, modes, usable, free):
    """Calls each of `names` twice on a fresh instance in each of `modes` (name, steps to
    get there), then twice after `free` (the FMI version's FreeInstance, by name); returns
    the calls made ("in a mode", "after free") and the problems found."""
    problems = []
    calls = {"in a mode": 0, "after free": 0}
    for mode, steps in modes:
        for name in names:
            handle = host.instantiate()
            for step in steps:
                assert step(handle) == OK, (mode, host.messages[-3:])
            for attempt in range(2):
                status, logged = call(host, name, handle)
                calls["in a mode"] += 1
                if status not in (OK, WARNING, ERROR):
                    problems.append(f"{name} in {mode} (call {attempt + 1}): status {status}")
                if status == ERROR and not logged:
                    problems.append(f"{name} in {mode}: an error status without a log line")
            # The instance still answers after whatever the call did.
            if not usable(handle):
                problems.append(f"{name} in {mode} left the instance unusable")
            host.functions[free](handle)
            for attempt in range(2):
                status, logged = call(host, name, handle)
                calls["after free"] += 1
                if status != ERROR:
                    problems.append(f"{name} after free: status {status}, not an error")
                elif not any(f"freed by {free}" in m for _, m in host.messages[-1:]):
                    problems.append(f"{name} after free: no log line saying so")
    return calls, problems


@pytest.mark.parametrize("cls", [FMU3Slave, FMU3Model], ids=["CoSimulation", "ModelExchange"])
def test_every_function_in_every_mode_twice_and_after_free(fmu_path, cls):
    host = Host(fmu_path, cls)
    names = exercised(host)
    assert len(names) >= 70, names

    calls, problems = every_function_in_every_mode(host, names, modes(host), fmi3_usable(host),
                                                   "fmi3FreeInstance")
    assert not problems, "\n".join(problems)
    COUNTS[cls.__name__] = calls
    print(f"\n{cls.__name__}: {calls['in a mode']} calls in a mode, "
          f"{calls['after free']} after free, {len(names)} functions: no crash")


def freed_twice_and_not_instances(host, names, usable, free_name):
    """Frees an instance twice (the FMI version's FreeInstance, by name), then calls each of
    `names` twice and the free once with a null, a foreign and a forged handle: each is an
    error with one log line saying which, the foreign memory untouched, a live instance
    unaffected. Returns the calls made."""
    free = host.functions[free_name]
    handle = host.instantiate()
    free(handle)
    free(handle)
    assert f"freed by {free_name}" in host.messages[-1][1], host.messages[-1]
    buffer = ctypes.create_string_buffer(4096)  # a real address of the host: not an instance
    foreign = ctypes.addressof(buffer)
    calls = 0
    for bad, says in [(None, "null"), (foreign, "not an instance"), (FORGED, "not an instance")]:
        free(bad)
        for name in names:
            for _ in range(2):
                before = len(host.messages)
                status, _ = call(host, name, bad)
                calls += 1
                assert status == ERROR, (name, bad, status)
                assert says in host.messages[-1][1] and len(host.messages) == before + 1, (
                    name, host.messages[-1])
    assert buffer.raw == b"\0" * 4096, "the foreign memory was written"
    # A live instance is unaffected by all of it.
    live = host.instantiate()
    assert usable(live)
    free(live)
    return calls


def fmi3_usable(host):
    """Whether an FMI 3.0 instance still answers (its 14 states)."""
    def usable(handle):
        count = ctypes.c_size_t(99)
        status = host.functions["fmi3GetNumberOfContinuousStates"](handle, ctypes.byref(count))
        return status == OK and count.value == 14

    return usable


@pytest.mark.parametrize("cls", [FMU3Slave, FMU3Model], ids=["CoSimulation", "ModelExchange"])
def test_free_twice_and_handles_that_are_not_instances(fmu_path, cls):
    host = Host(fmu_path, cls)
    calls = freed_twice_and_not_instances(host, exercised(host), fmi3_usable(host),
                                          "fmi3FreeInstance")
    COUNTS[cls.__name__ + " handles"] = calls
    print(f"\n{cls.__name__}: {calls} calls with null, foreign and forged handles: fmi3Error")


def test_instantiation_with_bad_arguments_is_null_with_a_log_line(fmu_path):
    host = Host(fmu_path, FMU3Slave)
    f = host.functions
    resources = (os.path.join(host.fmu.unzipDirectory, "resources") + "/").encode()
    cs, se = f["fmi3InstantiateCoSimulation"], f["fmi3InstantiateScheduledExecution"]
    cases = [
        ("wrong token", lambda: f["fmi3InstantiateCoSimulation"](
            b"x", b"{00000000-0000-0000-0000-000000000000}", resources, False, True, False,
            False, None, 0, None, host.logger, null(cs, 11)), "instantiation token"),
        ("event mode", lambda: f["fmi3InstantiateCoSimulation"](
            b"x", None, resources, False, True, True, False, None, 0, None, host.logger,
            null(cs, 11)), "Event Mode"),
        ("scheduled execution", lambda: f["fmi3InstantiateScheduledExecution"](
            b"x", None, resources, False, True, None, host.logger, null(se, 7), null(se, 8),
            null(se, 9)),
         "Model Exchange and Co-Simulation only"),
        ("no resources", lambda: f["fmi3InstantiateModelExchange"](
            b"x", None, b"/nonexistent/", False, True, None, host.logger),
         "parameters.toml"),
    ]
    for what, make, says in cases:
        before = len(host.messages)
        assert not make(), what
        assert len(host.messages) > before and says in host.messages[-1][1], (
            what, host.messages[before:])
    COUNTS["instantiation"] = len(cases)


def test_zz_counts_are_in_the_document():
    """Runs last (pytest keeps file order): the counts of the tests above, as a table."""
    expected = {"FMU3Slave", "FMU3Model", "FMU3Slave handles", "FMU3Model handles",
                "instantiation"}
    if not expected <= COUNTS.keys():
        pytest.skip("run with the other tests of this file")
    rows = [
        "| calls | Co-Simulation | Model Exchange |",
        "|---|---|---|",
        f"| every function in every mode, twice | {COUNTS['FMU3Slave']['in a mode']} "
        f"| {COUNTS['FMU3Model']['in a mode']} |",
        f"| the same after fmi3FreeInstance, twice | {COUNTS['FMU3Slave']['after free']} "
        f"| {COUNTS['FMU3Model']['after free']} |",
        f"| null, foreign and forged handles, twice | {COUNTS['FMU3Slave handles']} "
        f"| {COUNTS['FMU3Model handles']} |",
        f"| instantiation with bad arguments | {COUNTS['instantiation']} | |",
    ]
    table = "\n".join(rows)
    path = ROOT / "docs/robustness.md"
    document = path.read_text()
    start, stop = document.index(BEGIN), document.index(END) + len(END)
    generated = f"{BEGIN}\n{table}\n{END}"
    if os.environ.get("EMA_WRITE_DOCS") == "1":
        path.write_text(document[:start] + generated + document[stop:])
    else:
        assert document[start:stop] == generated, (
            "docs/robustness.md is stale between the FFI markers: rerun .ci/fmi with "
            "EMA_WRITE_DOCS=1")
