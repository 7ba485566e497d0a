//! What the honest vehicle did in a run, from the HalfCar outputs of `VehicleParameters` at every
//! communication point: how long each tyre was airborne, how often each axle hit a stop, how long
//! each actuator was at its force limit. A state counts for the step that follows the point it is
//! seen at, so each figure is exact to one communication step.

/// The figures of one run (front, rear).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VehicleSummary {
    /// Time with the contact flag at 0, s.
    pub airborne_time: [f64; 2],
    /// Times the stop force became non-zero (bump or rebound stop).
    pub bump_stop_hits: [usize; 2],
    /// Largest |stop force|, N.
    pub peak_bump_stop_force: [f64; 2],
    /// Time with the applied actuator force at its limit, s.
    pub saturated_time: [f64; 2],
    /// Smallest total tyre force, N (negative: the linear tyre pulls the wheel down).
    pub least_tyre_force: [f64; 2],
}

const COLUMNS: [&str; 8] = [
    "contact_front",
    "contact_rear",
    "bump_stop_force_front",
    "bump_stop_force_rear",
    "actuator_force_front",
    "actuator_force_rear",
    "tyre_force_front",
    "tyre_force_rear",
];

/// Streaming computation of a [`VehicleSummary`].
pub struct VehicleAccumulator {
    columns: [usize; 8],
    step: f64,
    limits: [f64; 2],
    on_stop: [bool; 2],
    summary: VehicleSummary,
}

impl VehicleAccumulator {
    /// None if the trace has no vehicle outputs (an FMU without them). `limits`: the plant's
    /// force limits, N.
    pub fn new(names: &[String], step: f64, limits: [f64; 2]) -> Option<VehicleAccumulator> {
        let mut columns = [0; 8];
        for (slot, name) in columns.iter_mut().zip(COLUMNS) {
            *slot = names.iter().position(|n| n == name)?;
        }
        Some(VehicleAccumulator {
            columns,
            step,
            limits,
            on_stop: [false; 2],
            summary: VehicleSummary { least_tyre_force: [f64::INFINITY; 2], ..VehicleSummary::default() },
        })
    }

    pub fn add(&mut self, row: &[f64]) {
        let v = |i: usize| row[self.columns[i]];
        let s = &mut self.summary;
        for axle in 0..2 {
            if v(axle) == 0.0 {
                s.airborne_time[axle] += self.step;
            }
            let stop = v(2 + axle);
            let on = stop != 0.0;
            if on && !self.on_stop[axle] {
                s.bump_stop_hits[axle] += 1;
            }
            self.on_stop[axle] = on;
            s.peak_bump_stop_force[axle] = s.peak_bump_stop_force[axle].max(stop.abs());
            if v(4 + axle).abs() >= self.limits[axle] * (1.0 - 1e-12) {
                s.saturated_time[axle] += self.step;
            }
            s.least_tyre_force[axle] = s.least_tyre_force[axle].min(v(6 + axle));
        }
    }

    pub fn finish(self) -> VehicleSummary {
        self.summary
    }
}
