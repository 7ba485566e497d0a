//! What the paper claims for each run of the bump table, declared once: its words on the peak
//! body displacement (Figs. 3 and 11 to 17, section 4.1) and the two RMSE pairs that survive of its
//! Table IV (the decentralized H-infinity design and the UKF-STC of its reference [9], another
//! vehicle). Its Table III is not in the text; docs/REPRODUCTION.md discusses every claim.

/// The paper's figures for one run (by the main job's run name).
pub struct Claim {
    pub run: &'static str,
    /// The peak body displacement as the paper words it, and where.
    pub displacement: &'static str,
    /// That displacement as a number, m, where the paper gives one.
    pub peak_x_b: Option<f64>,
    /// Table IV's RMSE of x_b (m) and phi (rad); the paper gives no units, these are assumed.
    pub rms: Option<(f64, f64)>,
    /// Its other claims on order and effort.
    pub effort: &'static str,
}

/// The runs the paper speaks of (LQR and Skyhook are baselines of this project, not the paper's).
pub const CLAIMS: [Claim; 9] = [
    Claim { run: "open loop", displacement: "about 7 cm (Fig. 3)", peak_x_b: Some(0.07), rms: None, effort: "" },
    Claim {
        run: "CentralizedPI",
        displacement: "about millimetres (Fig. 11)",
        peak_x_b: None,
        rms: None,
        effort: "least order and control effort; robust in less than 20 s",
    },
    Claim {
        run: "DecentralizedPIInverse",
        displacement: "approximately µm (Fig. 13)",
        peak_x_b: None,
        rms: None,
        effort: "ranks third in overshoot reduction",
    },
    Claim {
        run: "DecentralizedPIStateFeedback",
        displacement: "about nanometres (Fig. 14)",
        peak_x_b: None,
        rms: None,
        effort: "a little less effort than the first decentralized PI",
    },
    Claim {
        run: "DecentralizedPID",
        displacement: "takes longer to reach the nm range (Fig. 15); µm overshoot (4.1)",
        peak_x_b: None,
        rms: None,
        effort: "low order",
    },
    Claim {
        run: "SequentialPID",
        displacement: "about 15 µm less than DecentralizedPID (4.1)",
        peak_x_b: None,
        rms: None,
        effort: "low order; slightly more (or twice the) effort of DecentralizedPID",
    },
    Claim {
        run: "CentralizedHinf",
        displacement: "around millimetres",
        peak_x_b: None,
        rms: None,
        effort: "better than CentralizedPI with more effort",
    },
    Claim {
        run: "DecentralizedHinf",
        displacement: "to the picometre level",
        peak_x_b: None,
        rms: Some((8.4467e-11, 2.498e-11)),
        effort: "order twice the centralized one; a little more effort",
    },
    Claim {
        run: "UKF_STC",
        displacement: "",
        peak_x_b: None,
        rms: Some((28.701e-11, 77.269e-11)),
        effort: "Table IV quotes [9]: another vehicle, with an additional damper",
    },
];

/// The claim for the run `name`, if the paper makes one.
pub fn claim(name: &str) -> Option<&'static Claim> {
    CLAIMS.iter().find(|c| c.run == name)
}
