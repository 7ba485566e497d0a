"""The three-FMU SSP 1.0 systems ssp/<Controller>RoadLoop.ssp (written by build.rs, build/ssp.rs):
Road.fmu -> HalfCar.fmu (road_front, road_rear by name) <-> controller, with a parameter binding
that sets HalfCar's built-in bump_height to 0, and Road.fmu at its defaults, the paper's bump
(eq. 1). So the package is the two-FMU loop ssp/<Controller>Loop.ssp with the bump moved from the
plant into the road FMU.

1. Each package is valid SSP 1.0 (fmpy's schema validation), holds the three FMUs byte for byte as
   fmu/ has them, connects exactly the two-FMU loop's connections plus the road's two, and binds
   HalfCar.bump_height = 0.
2. libcosim (its own SSP parser, which applies the binding; fmpy's simulate_ssp ignores parameter
   bindings, so it is not the importer here) runs each package at the step it declares over the
   short bump scenario of loops.py, and its x_b, phi, u1, u2 are those of the two-FMU package run
   the same way, within 1 % of each signal's peak (traces and peaks). The difference is the road's
   sampling: libcosim's parallel master hands the plant the road height of the last communication
   point and holds it over the step, where the plant's built-in bump is integrated exactly within
   the step (measured at the declared steps, 5e-6 to 1e-4 s: 0.008 % (LQR x_b) to 0.38 %
   (DecentralizedPIInverse u2, at 1e-4 s) of the peak, printed with -s). Without the binding the
   plant would see the bump twice and the peaks would double: the comparison also checks that
   libcosim applied it.
"""

from __future__ import annotations

import re
import zipfile

import numpy as np
import pytest

from fmpy.ssp.ssd import read_ssd
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

from support.fmi import REPO
from support.loops import BUMP_TIME, PLANT, SIGNALS, T_END, controllers

log_output_level(CosimLogLevel.ERROR)

ROAD = "Road"
CONTROLLERS = controllers()
ROAD_SIGNALS = ("road_front", "road_rear")
TOLERANCE = 0.01


def package(controller: str, road: bool):
    path = REPO / "ssp" / f"{controller}{'Road' if road else ''}Loop.ssp"
    assert path.is_file(), f"{path} missing: run `cargo build --release` first"
    return path


def declared_step(path) -> float:
    with zipfile.ZipFile(path) as z:
        ssd = z.read("SystemStructure.ssd").decode()
    return float(re.search(r'baseStepSize="([^"]+)"', ssd).group(1))


def test_every_controller_has_its_three_fmu_package():
    assert len(CONTROLLERS) >= 5
    assert sorted(p.stem for p in (REPO / "ssp").glob("*RoadLoop.ssp")) == sorted(f"{c}RoadLoop" for c in CONTROLLERS)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_the_package_is_the_two_fmu_loop_plus_the_road(controller):
    path = package(controller, road=True)
    with zipfile.ZipFile(path) as z:
        for fmu in (ROAD, PLANT, controller):
            assert z.read(f"resources/{fmu}.fmu") == (REPO / "fmu" / f"{fmu}.fmu").read_bytes()
    ssd = read_ssd(str(path), validate=True)
    two = read_ssd(str(package(controller, road=False)), validate=True)
    assert [e.name for e in ssd.system.elements] == [ROAD, PLANT, controller]
    connections = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    expected = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in two.system.connections}
    expected |= {(ROAD, s, PLANT, s) for s in ROAD_SIGNALS}
    assert connections == expected
    bindings = {e.name: [(p.name, float(p.value)) for b in e.parameterBindings for s in b.parameterValues
                         for p in s.parameters] for e in ssd.system.elements}
    assert bindings == {ROAD: [], PLANT: [("bump_height", 0.0)], controller: []}
    assert declared_step(path) == declared_step(package(controller, road=False))


def run(path, h: float, bump_time: tuple[str, float], observed: dict[str, list[str]]):
    """libcosim over [0, T_END] at step h from the package; {(slave, variable): samples at t_1 .. t_n}."""
    h_ns = int(round(h * 1e9))
    ex = CosimExecution.from_ssp_file(str(path), step_size=h_ns)
    index = {info.name.decode(): info.index for info in ex.slave_infos()}
    refs = {name: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for name, i in index.items()}
    slave, variable = bump_time
    assert ex.real_initial_value(index[slave], refs[slave][variable], BUMP_TIME if variable == "bump_time" else 0.0)
    n = int(round(T_END * 1e9 / h_ns))
    observer = CosimObserver.create_time_series(buffer_size=n + 2)
    assert ex.add_observer(observer)
    for name, variables in observed.items():
        for v in variables:
            assert observer.start_time_series(index[name], refs[name][v], CosimVariableType.REAL)
    assert ex.simulate_until(n * h_ns), ex.status()
    out = {}
    for name, variables in observed.items():
        for v in variables:
            _, steps, values = observer.time_series_real_samples(index[name], refs[name][v], from_step=1, sample_count=n)
            assert list(steps) == list(range(1, n + 1))
            out[(name, v)] = np.array(values)
    return out


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_libcosim_runs_the_three_fmu_package_as_the_two_fmu_loop(controller):
    h = declared_step(package(controller, road=True))
    observed = {PLANT: ["x_b", "phi"], controller: ["u1", "u2"]}
    three = run(package(controller, road=True), h, (ROAD, "bump_time"),
                {**observed, PLANT: ["x_b", "phi", *ROAD_SIGNALS]})
    two = run(package(controller, road=False), h, (PLANT, "bump_time"), observed)
    # The road reached the plant: the bump, H = 0.1 m, under the front wheel.
    assert np.max(three[(PLANT, "road_front")]) == pytest.approx(0.1, rel=1e-3)
    worst = {}
    for s in SIGNALS:
        key = (PLANT if s in ("x_b", "phi") else controller, s)
        peak = np.max(np.abs(two[key]))
        worst[s] = np.max(np.abs(three[key] - two[key])) / peak
        assert np.max(np.abs(three[key])) == pytest.approx(peak, rel=TOLERANCE), s
    print(f"{controller} at h = {h:g}: three-FMU vs two-FMU package, largest difference / peak: "
          + ", ".join(f"{s} {v:.2e}" for s, v in worst.items()))
    for s, v in worst.items():
        assert v <= TOLERANCE, (s, v)
