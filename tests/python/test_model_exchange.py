"""FMI 2.0 Model Exchange in the same FMUs: the importer's own solver integrates the plant, and
the plant and a controller together, with no communication step at all.

- HalfCar alone: fmpy's simulate_fmu with CVode against the independent open-loop reference.
- HalfCar + controller: both FMUs as Model Exchange instances, their continuous states stacked and
  integrated by scipy's solve_ivp (a stand-in for any importer's solver), stopping at the time
  events the plant announces (the wheels getting on and off the bump). The result matches the
  continuous closed-loop reference of tests/reference/controllers/ (tests/reference/hinf/ for the
  H-infinity controllers), which no co-simulation at a practical step does for the high-gain
  controllers.
"""

from __future__ import annotations

import pytest

from fmpy import simulate_fmu

from support.controllers import ALL_CONTROLLERS, compared_signals
from support.cosim import load
from support.fmi import controller_reference, read_reference
from support.model_exchange import ME_TOLERANCE, MeInstance, closed_loop_model_exchange, peak_error


def test_halfcar_model_exchange_with_cvode_matches_the_open_loop_reference():
    # fmpy sets CVode's absolute tolerance to rtol x the nominal 1 of every state, so at rtol 1e-6 a
    # 6 mm peak is held to about 1e-3 of itself: the answer then moves with CVode's step sequence
    # (0.03 to 0.14 % of the peak of phi for the same right-hand side with 8 or 10 states); at
    # rtol 1e-7 it is 3e-5.
    ref = read_reference("open_loop_bump.csv")
    result = simulate_fmu(str(load("HalfCar").path), fmi_type="ModelExchange", solver="CVode",
                          relative_tolerance=1e-7, stop_time=10.0, output_interval=1e-3, output=["x_b", "phi"])
    for name in ("x_b", "phi"):
        error = peak_error(result["time"], result[name], ref["time"], ref[name])
        print(f"HalfCar ME (CVode, rtol 1e-7) {name}: max error {error:.2e} of peak")
        assert error < ME_TOLERANCE


def test_time_events_are_announced_where_the_wheels_meet_the_bump():
    plant = MeInstance("HalfCar")
    try:
        events = [plant.next_event]
        while events[-1] is not None:
            plant.model.enterEventMode()
            plant.model.setTime(events[-1])
            events.append(plant.event_update())
        wheelbase_delay = (1.271 + 1.71299) / (60 / 3.6)
        expected = [3.0, 3.03, 3.0 + wheelbase_delay, 3.03 + wheelbase_delay, None]
        assert events[:-1] == pytest.approx(expected[:-1], abs=1e-12) and events[-1] is None
    finally:
        plant.free()


@pytest.mark.parametrize("name", ALL_CONTROLLERS)
def test_closed_loop_in_model_exchange_matches_the_continuous_reference(name):
    time, data = closed_loop_model_exchange(name)
    ref = controller_reference(name)
    for signal in compared_signals(name):
        error = peak_error(time, data[signal], ref["time"], ref[signal])
        print(f"{name} ME {signal}: max error {error:.2e} of peak")
        assert error < ME_TOLERANCE, (signal, error)


# DecentralizedHinf's presets (docs/LEVELS.md) against the SLICOT design of the same weight
# (tests/reference/hinf/hinf_reference.py). Preset 1 measures 1.1e-4 of peak in x_b and phi, 7e-6 in u1,
# u2 (the default, in the test above, 1.4e-4 and 4e-5). Preset 2 (loop crossover 1.7e5 rad/s, controller
# poles up to 1.1e7 rad/s) needs a constant Jacobian and scaled tolerances to get through the run: it is
# checked in test_levels.py against the exact closed loop of the same SLICOT design.
PRESET_REFERENCES = {1: "DecentralizedHinf_preset1"}


@pytest.mark.parametrize("preset", sorted(PRESET_REFERENCES))
def test_decentralized_hinf_preset_in_model_exchange_matches_the_slycot_design(preset):
    time, data = closed_loop_model_exchange("DecentralizedHinf", params={"preset": preset})
    ref = read_reference(f"hinf/{PRESET_REFERENCES[preset]}.csv")
    for signal in ("x_b", "phi", "u1", "u2"):
        error = peak_error(time, data[signal], ref["time"], ref[signal])
        print(f"DecentralizedHinf preset {preset} ME {signal}: max error {error:.2e} of peak")
        assert error < ME_TOLERANCE, (signal, error)
