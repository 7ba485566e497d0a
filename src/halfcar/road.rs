//! The road bump of eq. (1): y(t) = H/2 (1 - cos(2 pi v t / L)) for 0 <= t <= L/v, else 0,
//! met by the front wheel at `bump_time` and by the rear wheel (b1 + b2)/v later.

use std::f64::consts::PI;

/// One wheel's encounter with the cosine bump.
#[derive(Clone, Debug, PartialEq)]
pub struct BumpEncounter {
    /// Bump height H, m.
    pub height: f64,
    /// When the wheel reaches the bump, s.
    pub start: f64,
    /// How long the wheel is on the bump, L / v, s.
    pub duration: f64,
    /// 2 pi v / L, rad/s.
    pub angular_frequency: f64,
}

impl BumpEncounter {
    pub fn new(height: f64, length: f64, speed: f64, start: f64) -> BumpEncounter {
        BumpEncounter { height, start, duration: length / speed, angular_frequency: 2.0 * PI * speed / length }
    }

    pub fn end(&self) -> f64 {
        self.start + self.duration
    }

    /// Road height under the wheel at `time` (eq. 1).
    pub fn height_at(&self, time: f64) -> f64 {
        if self.is_on_bump(time) {
            0.5 * self.height * (1.0 - (self.angular_frequency * (time - self.start)).cos())
        } else {
            0.0
        }
    }

    /// d/dt of the road height under the wheel at `time`.
    pub fn slope_at(&self, time: f64) -> f64 {
        if self.is_on_bump(time) {
            0.5 * self.height * self.angular_frequency * (self.angular_frequency * (time - self.start)).sin()
        } else {
            0.0
        }
    }

    pub fn is_on_bump(&self, time: f64) -> bool {
        time >= self.start && time <= self.end()
    }

    /// (cos, sin) of the bump's phase at `time`: the initial value of its exosystem.
    pub fn phase(&self, time: f64) -> (f64, f64) {
        let angle = self.angular_frequency * (time - self.start);
        (angle.cos(), angle.sin())
    }
}

/// The bump under both wheels.
#[derive(Clone, Debug, PartialEq)]
pub struct RoadBump {
    pub front: BumpEncounter,
    pub rear: BumpEncounter,
    /// The four breakpoints in increasing order.
    sorted: [f64; 4],
}

impl RoadBump {
    /// The bump of the `RoadBump` interface block on a car of wheelbase b1 + b2.
    #[must_use]
    pub fn from_block(block: &crate::generated::blocks::RoadBump, wheelbase: f64) -> RoadBump {
        RoadBump::new(
            block.bump_height,
            block.bump_length,
            block.speed,
            block.bump_time,
            wheelbase,
            block.rear_delay_enabled,
        )
    }

    /// The paper's scenario with the rear wheel delayed by (b1 + b2)/speed when `rear_delay`.
    pub fn new(height: f64, length: f64, speed: f64, front_time: f64, wheelbase: f64, rear_delay: bool) -> RoadBump {
        let rear_time = if rear_delay { front_time + wheelbase / speed } else { front_time };
        let front = BumpEncounter::new(height, length, speed, front_time);
        let rear = BumpEncounter::new(height, length, speed, rear_time);
        let mut sorted = [front.start, front.end(), rear.start, rear.end()];
        sorted.sort_by(f64::total_cmp);
        RoadBump { front, rear, sorted }
    }

    /// When a wheel gets on or off the bump: where the road input changes form.
    pub fn breakpoints(&self) -> [f64; 4] {
        [self.front.start, self.front.end(), self.rear.start, self.rear.end()]
    }

    /// The segments of a step from `from` to `to`: `from`, every breakpoint strictly inside, in
    /// order and without repeats, and `to`; the first `count` entries of the array are used.
    pub fn cuts(&self, from: f64, to: f64) -> ([f64; 6], usize) {
        let mut cuts = [from; 6];
        let mut count = 1;
        for t in self.sorted {
            if t > from && t < to && t != cuts[count - 1] {
                cuts[count] = t;
                count += 1;
            }
        }
        cuts[count] = to;
        (cuts, count + 1)
    }
}
