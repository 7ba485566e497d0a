"""Driving FMU instances through fmpy: the process-wide log recorder and callbacks, instances, references.

The FMU under test is fmu/HalfCar.fmu, packaged by `cargo build --release`. The expected numbers
come from the independent Python reference in tests/reference/ (CSV files), never from the FMU.

Logging: fmpy's native logger proxy (fmpy.logging.addLoggerProxy) formats the FMU's printf-style
log messages the way a C importer would and forwards them to ONE process-wide Python callback
(the proxy keeps a single global target). So this module installs one recorder for the whole
process; every record keeps the instance name, which the tests make unique per instance.
"""

from __future__ import annotations

import itertools
import threading
from ctypes import byref
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Error,
)

REPO = Path(__file__).resolve().parents[3]
FMU_PATH = REPO / "fmu" / "HalfCar.fmu"
REFERENCE_DIR = REPO / "tests" / "reference"

STATUS_LABELS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


# --------------------------------------------------------------------------------------------
# Log recording
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LogRecord:
    instance: str
    status: int
    category: str
    message: str

    def __str__(self) -> str:
        label = STATUS_LABELS[self.status] if 0 <= self.status < len(STATUS_LABELS) else self.status
        return f"[{self.instance}] {label} {self.category}: {self.message}"


class LogRecorder:
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.records: list[LogRecord] = []

    def __call__(self, _env, instance_name, status, category, message) -> None:
        def dec(b):
            return b.decode("utf-8", errors="replace") if b is not None else ""

        rec = LogRecord(dec(instance_name), int(status), dec(category), dec(message))
        with self._lock:
            self.records.append(rec)

    def for_instance(self, name: str) -> list[LogRecord]:
        with self._lock:
            return [r for r in self.records if r.instance == name]

    def since(self, mark: int) -> list[LogRecord]:
        with self._lock:
            return self.records[mark:]

    def mark(self) -> int:
        with self._lock:
            return len(self.records)


LOG = LogRecorder()

# One callbacks struct for the whole process: the FMU may keep the pointer for the lifetime of
# the instance, so it must never be garbage collected.
CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = fmi2CallbackLoggerTYPE(LOG)
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
# stepFinished and componentEnvironment stay NULL (zero-initialised struct).

from fmpy.logging import addLoggerProxy  # noqa: E402

addLoggerProxy(byref(CALLBACKS))

_names = itertools.count()


def unique_name(prefix: str) -> str:
    return f"{prefix}_{next(_names)}"


# --------------------------------------------------------------------------------------------
# FMU, model description, references
# --------------------------------------------------------------------------------------------


def read_reference(name: str) -> np.ndarray:
    """A reference CSV as a structured array (first column is time, named 'time' or 't')."""
    path = REFERENCE_DIR / name
    assert path.is_file(), f"reference {path} missing"
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=float, encoding="utf-8")
    names = list(data.dtype.names)
    if "time" not in names:
        data.dtype.names = ["time"] + names[1:]
    for col in ("x_b", "phi"):
        assert col in data.dtype.names, f"{name}: no column {col!r} in {data.dtype.names}"
    return data


def controller_reference(name: str) -> np.ndarray:
    """The continuous closed-loop reference of a controller: tests/reference/controllers/<name>.csv
    (PI/PID, designs.py), tests/reference/hinf/<name>.csv (H-infinity, SLICOT) or
    tests/reference/baselines/<name>.csv (LQR, Skyhook, and UKF_STC's sampled-data loop)."""
    for folder in ("controllers", "hinf", "baselines"):
        if (REFERENCE_DIR / folder / f"{name}.csv").is_file():
            return read_reference(f"{folder}/{name}.csv")
    raise AssertionError(f"no continuous reference for {name} in tests/reference/controllers, hinf or baselines")


def max_error_vs_reference(t, y, ref_t, ref_y) -> tuple[float, float, float]:
    """(max |y - ref| at the reference sample times, peak |ref|, time of the max error).

    y is interpolated linearly at ref_t; the tests sample at the reference's own times, so the
    interpolation is normally exact."""
    t = np.asarray(t)
    ref_t = np.asarray(ref_t)
    assert ref_t[0] >= t[0] - 1e-12 and ref_t[-1] <= t[-1] + 1e-9, "reference outside simulated span"
    yi = np.interp(ref_t, t, y)
    err = np.abs(yi - ref_y)
    i = int(np.argmax(err))
    return float(err[i]), float(np.max(np.abs(ref_y))), float(ref_t[i])


# --------------------------------------------------------------------------------------------
# Driving instances
# --------------------------------------------------------------------------------------------


def new_slave(unzipdir, md, name: str | None = None, guid: str | None = None,
              logging_on: bool = True) -> FMU2Slave:
    """An instantiated FMU2Slave whose log goes to LOG (raises if fmi2Instantiate returns NULL)."""
    slave = FMU2Slave(
        guid=md.guid if guid is None else guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name or unique_name("py"),
    )
    try:
        slave.instantiate(callbacks=CALLBACKS, loggingOn=logging_on)
    except Exception:
        slave.freeLibrary()
        raise
    return slave


def initialize(slave: FMU2Slave, vr: dict[str, int] | None = None, params: dict | None = None,
               start: float = 0.0, stop: float | None = 10.0) -> None:
    slave.setupExperiment(startTime=start, stopTime=stop)
    if params:
        set_params(slave, vr, params)
    slave.enterInitializationMode()
    slave.exitInitializationMode()


def set_params(slave: FMU2Slave, vr: dict[str, int], params: dict) -> None:
    """bool -> fmi2SetBoolean, int -> fmi2SetInteger (an Integer parameter such as `preset`), anything
    else -> fmi2SetReal."""
    for name, value in params.items():
        if isinstance(value, bool):
            slave.setBoolean([vr[name]], [value])
        elif isinstance(value, int):
            slave.setInteger([vr[name]], [value])
        else:
            slave.setReal([vr[name]], [float(value)])


def run(slave: FMU2Slave, vr: dict[str, int], t0: float, t_end: float, h: float,
        outputs=("x_b", "phi"), inputs=None, every: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """doStep from t0 to t_end with step h; returns (times, values[n, len(outputs)]).

    Times are t0 + k h (no accumulation). Samples are taken at t0 and after every `every`-th
    step. inputs(t) -> {name: value} is applied before each step, at the step's start time
    (zero-order hold over the step)."""
    n = int(round((t_end - t0) / h))
    assert abs(t0 + n * h - t_end) < 1e-9 * max(1.0, abs(t_end))
    out_vrs = [vr[o] for o in outputs]
    times = [t0]
    values = [slave.getReal(out_vrs)]
    for k in range(n):
        t = t0 + k * h
        if inputs is not None:
            u = inputs(k, t)
            if u:
                slave.setReal([vr[name] for name in u], [float(x) for x in u.values()])
        slave.doStep(t, h)
        if (k + 1) % every == 0 or k + 1 == n:
            times.append(t0 + (k + 1) * h)
            values.append(slave.getReal(out_vrs))
    return np.array(times), np.array(values)


def free(slave: FMU2Slave, terminate: bool = True) -> None:
    if terminate:
        try:
            slave.terminate()
        except FMICallException:
            pass
    slave.freeInstance()


def assert_error(exc_info, status: int = fmi2Error) -> None:
    e = exc_info.value
    assert isinstance(e, FMICallException), f"expected an FMICallException, got {e!r}"
    assert e.status == status, f"{e.function} returned {e.status}, expected {status}"


def assert_bad_call_refused(unzipdir, md, vr, log_categories, state, call, expected, probe):
    """Makes `call(slave, vr)` in `state` ('instantiated', 'initializationMode', 'initialized'):
    it must raise fmi2Error, log `expected` (lower case) with the instance name and a category of
    the modelDescription, and leave the process able to reset, initialize and step the instance
    (after which the output `probe` reads 0)."""
    name = unique_name("bad")
    s = new_slave(unzipdir, md, name=name)
    try:
        if state in ("initializationMode", "initialized"):
            s.setupExperiment(startTime=0.0, stopTime=10.0)
            s.enterInitializationMode()
            if state == "initialized":
                s.exitInitializationMode()
                s.doStep(0.0, 1e-3)
        mark = LOG.mark()
        with pytest.raises(FMICallException) as exc:
            call(s, vr)
        assert_error(exc)
        errs = [r for r in LOG.since(mark) if r.status >= fmi2Error]
        assert errs, "no error message in the log"
        for r in errs:
            assert r.instance == name, f"message without the instance name: {r}"
            assert r.category in log_categories, f"category not in modelDescription: {r}"
        assert any(expected in r.message.lower() for r in errs), \
            f"expected {expected!r} in {[str(r) for r in errs]}"
        # the process lives on: the instance can be reset and used again
        s.reset()
        initialize(s, vr)
        s.doStep(0.0, 1e-3)
        assert s.getReal([vr[probe]]) == [0.0]
    finally:
        free(s)
