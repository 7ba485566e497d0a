//! FMU state snapshots and their serialized form.
//!
//! The serialized form is plain, versioned data with a check, never a memory image:
//!
//! ```text
//! magic "HCFMI2ST" | format version u32 | GUID length u32 | GUID bytes | payload length u64 |
//! payload | FNV-1a 64 checksum of everything before it (u64)
//! payload = life u32 | kind u8 (fmi2Type) | model_ready u8 | time f64 | has_stop u8 | stop_time f64 |
//!           value count u32 | (tag u8, value)* | input derivative per value f64* |
//!           state count u32 | f64* | discrete state (the model's mode word) u64
//! ```
//! All numbers little-endian. A truncated, corrupted or foreign blob is refused with the reason;
//! so is one whose content no sequence of calls can produce ([`validate`]): of the other kind,
//! in a state of the other kind's state machine, at a non-finite time, with a parameter or input
//! the setters would refuse, a non-finite input derivative or state.

use super::instance::{Kind, LifeState};
use super::types::{fmi2CoSimulation, fmi2ModelExchange};
use super::variables::{Causality, ModelInfo, Value, Values, VarType, Variability};
use crate::model::Model;

const MAGIC: &[u8; 8] = b"HCFMI2ST";
const FORMAT_VERSION: u32 = 4;

/// What fmi2GetFMUstate captures. `model` is a clone of the live model (so a restored state
/// continues bit for bit); a de-serialized snapshot has none and is rebuilt from its values.
pub struct Snapshot {
    pub kind: Kind,
    pub values: Values,
    pub states: Vec<f64>,
    /// `Model::discrete_state` (the mode of a piecewise-affine model).
    pub discrete_state: u64,
    pub model: Option<Box<dyn Model>>,
    pub life: LifeState,
    pub time: f64,
    pub stop_time: Option<f64>,
    pub model_ready: bool,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |hash, b| (hash ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3))
}

#[must_use]
#[allow(
    clippy::cast_possible_truncation,
    reason = "lengths of the model's variable and state tables, of its GUID and of strings, all below 4 GiB"
)]
pub fn serialize(info: &ModelInfo, snapshot: &Snapshot) -> Vec<u8> {
    let mut payload = Vec::new();
    payload.extend((snapshot.life as u32).to_le_bytes());
    let kind = match snapshot.kind {
        Kind::CoSimulation => fmi2CoSimulation,
        Kind::ModelExchange => fmi2ModelExchange,
    };
    payload.push(kind as u8);
    payload.push(u8::from(snapshot.model_ready));
    payload.extend(snapshot.time.to_le_bytes());
    payload.push(u8::from(snapshot.stop_time.is_some()));
    payload.extend(snapshot.stop_time.unwrap_or(0.0).to_le_bytes());
    payload.extend((snapshot.values.len() as u32).to_le_bytes());
    for value in &snapshot.values.slots() {
        match value {
            Value::Real(v) => {
                payload.push(0);
                payload.extend(v.to_le_bytes());
            }
            Value::Integer(v) => {
                payload.push(1);
                payload.extend(v.to_le_bytes());
            }
            Value::Boolean(v) => {
                payload.push(2);
                payload.push(u8::from(*v));
            }
            Value::String(v) => {
                payload.push(3);
                payload.extend((v.len() as u32).to_le_bytes());
                payload.extend(v.as_bytes());
            }
        }
    }
    for rate in snapshot.values.rates() {
        payload.extend(rate.to_le_bytes());
    }
    payload.extend((snapshot.states.len() as u32).to_le_bytes());
    for x in &snapshot.states {
        payload.extend(x.to_le_bytes());
    }
    payload.extend(snapshot.discrete_state.to_le_bytes());

    let mut bytes = Vec::with_capacity(payload.len() + 64);
    bytes.extend(MAGIC);
    bytes.extend(FORMAT_VERSION.to_le_bytes());
    bytes.extend((info.guid.len() as u32).to_le_bytes());
    bytes.extend(info.guid.as_bytes());
    bytes.extend((payload.len() as u64).to_le_bytes());
    bytes.extend(payload);
    let check = fnv1a(&bytes);
    bytes.extend(check.to_le_bytes());
    bytes
}

/// A cursor over the blob that reports, instead of panicking, when the data runs out.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|end| *end <= self.bytes.len());
        let end = end.ok_or_else(|| format!("the serialized FMU state is truncated at byte {}", self.at))?;
        let slice = &self.bytes[self.at..end];
        self.at = end;
        Ok(slice)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N)?);
        Ok(out)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.array::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.array()?))
    }
}

pub fn deserialize(info: &ModelInfo, bytes: &[u8]) -> Result<Snapshot, String> {
    let invalid = |why: String| format!("the serialized FMU state is invalid: {why}");
    if bytes.len() < MAGIC.len() + 8 || &bytes[..MAGIC.len()] != MAGIC {
        return Err(invalid("it does not start with the HCFMI2ST marker (not a state of this FMU)".into()));
    }
    let (body, check) = bytes.split_at(bytes.len() - 8);
    let mut reader = Reader { bytes: body, at: MAGIC.len() };
    let version = reader.u32().map_err(invalid)?;
    if version != FORMAT_VERSION {
        return Err(invalid(format!("format version {version}, this FMU reads version {FORMAT_VERSION}")));
    }
    let guid_length = reader.u32().map_err(invalid)? as usize;
    let guid = reader.take(guid_length).map_err(invalid)?;
    if guid != info.guid.as_bytes() {
        return Err(invalid(format!(
            "it belongs to GUID {}, not to {} {}",
            String::from_utf8_lossy(guid),
            info.model_identifier,
            info.guid
        )));
    }
    let payload_length = reader.u64().map_err(invalid)?;
    if payload_length != (body.len() - reader.at) as u64 {
        return Err(invalid(format!(
            "truncated or padded: {} payload bytes announced, {} present",
            payload_length,
            body.len() - reader.at
        )));
    }
    let expected = u64::from_le_bytes(check.try_into().map_err(|_| invalid("no checksum".into()))?);
    if fnv1a(body) != expected {
        return Err(invalid("the checksum does not match (corrupted data)".into()));
    }

    let life = reader.u32().map_err(invalid)?;
    let life = LifeState::from_code(life).ok_or_else(|| invalid(format!("unknown instance state {life}")))?;
    let kind = match i32::from(reader.u8().map_err(invalid)?) {
        k if k == fmi2CoSimulation => Kind::CoSimulation,
        k if k == fmi2ModelExchange => Kind::ModelExchange,
        other => return Err(invalid(format!("unknown instance kind {other}"))),
    };
    let model_ready = reader.u8().map_err(invalid)? != 0;
    let time = reader.f64().map_err(invalid)?;
    let has_stop = reader.u8().map_err(invalid)? != 0;
    let stop = reader.f64().map_err(invalid)?;
    let count = reader.u32().map_err(invalid)? as usize;
    if count != info.variables.len() {
        return Err(invalid(format!("{count} values, {} has {}", info.model_identifier, info.variables.len())));
    }
    let mut slots = Vec::with_capacity(count);
    for _ in 0..count {
        let value = match reader.u8().map_err(invalid)? {
            0 => Value::Real(reader.f64().map_err(invalid)?),
            1 => Value::Integer(i32::from_le_bytes(reader.array().map_err(invalid)?)),
            2 => Value::Boolean(reader.u8().map_err(invalid)? != 0),
            3 => {
                let n = reader.u32().map_err(invalid)? as usize;
                let text = reader.take(n).map_err(invalid)?;
                Value::String(String::from_utf8(text.to_vec()).map_err(|_| invalid("a string is not UTF-8".into()))?)
            }
            tag => return Err(invalid(format!("unknown value tag {tag}"))),
        };
        slots.push(value);
    }
    let mut values = Values::new(info.variables);
    values.replace_all(slots).map_err(invalid)?;
    let rates = (0..count).map(|_| reader.f64()).collect::<Result<Vec<f64>, String>>().map_err(invalid)?;
    values.replace_rates(rates).map_err(invalid)?;
    let state_count = reader.u32().map_err(invalid)? as usize;
    if state_count > body.len() / 8 {
        return Err(invalid(format!("{state_count} states announced in {} bytes", body.len())));
    }
    let states = (0..state_count).map(|_| reader.f64()).collect::<Result<Vec<f64>, String>>().map_err(invalid)?;
    let discrete_state = reader.u64().map_err(invalid)?;
    if reader.at != body.len() {
        return Err(invalid(format!("{} bytes left over", body.len() - reader.at)));
    }
    Ok(Snapshot {
        kind,
        values,
        states,
        discrete_state,
        model: None,
        life,
        time,
        stop_time: has_stop.then_some(stop),
        model_ready,
    })
}

/// Refuses a snapshot (de-serialized: crafted or from another instance) that the instance
/// `kind` of `info` could not have made: the checks of fmi2Instantiate (kind), of the state
/// machine, of fmi2SetupExperiment / fmi2DoStep (time), and of fmi2SetReal / fmi2SetInteger /
/// fmi2SetRealInputDerivatives on every parameter, input and input derivative; every state finite.
pub fn validate(info: &ModelInfo, kind: Kind, snapshot: &Snapshot) -> Result<(), String> {
    let invalid = |why: String| Err(format!("the FMU state is refused: {why}"));
    if snapshot.kind != kind {
        return invalid(format!(
            "it is a state of a {} instance, this instance was instantiated for {}",
            snapshot.kind.name(),
            kind.name()
        ));
    }
    if !kind.lives_in(snapshot.life) {
        return invalid(format!("state {} is not one of the {} state machine", snapshot.life.name(), kind.name()));
    }
    let time = snapshot.time;
    if !time.is_finite() {
        return invalid(format!("its time {time} is not finite"));
    }
    if let Some(stop) = snapshot.stop_time {
        if !stop.is_finite() || time > stop + 1e-9 * stop.abs().max(1.0) {
            return invalid(format!("its stop time {stop} is not finite or lies before its time {time}"));
        }
    }
    for (vr, variable) in info.variables.iter().enumerate() {
        let settable = matches!(variable.causality, Causality::Parameter | Causality::Input);
        let checked = match variable.var_type {
            VarType::Real if settable => variable.check_range(snapshot.values.real(vr)),
            VarType::Integer if settable => variable.check_range(f64::from(snapshot.values.integer(vr))),
            _ => Ok(()),
        };
        checked.or_else(invalid)?;
        let rate = snapshot.values.rate(vr);
        let ramped_input = variable.causality == Causality::Input && variable.variability == Variability::Continuous;
        if !rate.is_finite() || (rate != 0.0 && !ramped_input) {
            return invalid(format!(
                "the input derivative {rate} of {} is not one fmi2SetRealInputDerivatives accepts",
                variable.name
            ));
        }
    }
    if let Some(bad) = snapshot.states.iter().find(|x| !x.is_finite()) {
        return invalid(format!("a continuous state is {bad}"));
    }
    Ok(())
}
