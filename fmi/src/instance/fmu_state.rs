//! FMU states: taking, restoring, serializing and deserializing snapshots of the instance, and
//! the checks that a state fits this instance (model, edition, interface type) and that a
//! decoded one is a state this FMU could have reached. The C side owns the pointers
//! (`ffi/shared.rs`).

use super::common::{Instance, Status};
use crate::logging::num;
use crate::model::{Access, Model};
use crate::sequence::{Func, MachineState};
use crate::snapshot::{self, Core, Snapshot, TimeFloor};

impl<M: Model> Instance<M> {
    /// fmi2GetFMUstate: a copy of everything but the logger.
    pub fn get_state(&mut self) -> Result<Snapshot<M>, Status> {
        self.check(Func::GetFmuState)?;
        Ok(Snapshot::new(
            self.guid,
            self.edition.version,
            self.core.clone(),
            self.time_floor,
        ))
    }

    /// fmi2SetFMUstate.
    pub fn set_state(&mut self, s: &Snapshot<M>) -> Status {
        let func = self.name(Func::SetFmuState);
        if let Err(st) = self.check(Func::SetFmuState) {
            return st;
        }
        if !s.belongs_to(self.guid) {
            return self.fail(func, "the FMU state was not created by this model");
        }
        if let Err(e) = self.same_version(s) {
            return self.fail(func, &e);
        }
        if let Err(e) = self.state_fits(s.core.state) {
            return self.fail(func, &e);
        }
        self.core = s.core.clone();
        self.time_floor = s.floor;
        self.preview = None;
        self.dirty = true;
        self.touch();
        Status::Ok
    }

    /// Was `s` made by an instance of this FMI version? (An FMI 2.0 state pointer passed to
    /// fmi3SetFMUState, or the reverse, is refused: the states of the two versions differ.)
    fn same_version(&self, s: &Snapshot<M>) -> Result<(), String> {
        if s.version == self.edition.version {
            return Ok(());
        }
        let (theirs, ours) = (s.version.edition().title, self.edition.title);
        Err(format!(
            "the FMU state was made by an {theirs} instance; an {ours} instance takes only {ours} FMU states"
        ))
    }

    /// Can an instance of this interface type be in `state`, and take an FMU state there? (An
    /// FMU state taken by a co-simulation instance in stepComplete cannot be restored into a
    /// Model Exchange one; no FMU state is taken in FMI 2.0's `fatal`, so a buffer that says
    /// so is forged.)
    fn state_fits(&self, state: MachineState) -> Result<(), String> {
        if !self
            .edition
            .allowed(Func::GetFmuState, self.interface, state)
            && self.edition.has_state(self.interface, state)
        {
            Err(format!(
                "the FMU state is in state {}, in which no FMU state can be taken",
                self.edition.state_name(state)
            ))
        } else if self.edition.has_state(self.interface, state) {
            Ok(())
        } else {
            Err(format!(
                "the FMU state is in state {}, which {} {} instance does not have",
                self.edition.state_name(state),
                self.edition.instance_of,
                self.interface.name()
            ))
        }
    }

    /// fmi2SerializeFMUstate of a snapshot.
    pub fn serialize(&mut self, s: &Snapshot<M>) -> Result<Vec<u8>, Status> {
        let func = self.name(Func::SerializeFmuState);
        self.check(Func::SerializeFmuState)?;
        if !s.belongs_to(self.guid) {
            return Err(self.fail(func, "the FMU state was not created by this model"));
        }
        if let Err(e) = self.same_version(s) {
            return Err(self.fail(func, &e));
        }
        snapshot::serialize(self.guid, &s.core).map_err(|e| self.fail(func, &e))
    }

    /// fmi2DeSerializeFMUstate: verify and decode a buffer.
    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<Snapshot<M>, Status> {
        let func = self.name(Func::DeSerializeFmuState);
        self.check(Func::DeSerializeFmuState)?;
        let checked = snapshot::deserialize::<M>(self.guid, bytes).and_then(|mut core| {
            self.check_restored(&mut core)?;
            Ok(core)
        });
        match checked {
            Ok(core) => {
                // the serialized form has no call history: not before the state's own time
                let floor = TimeFloor {
                    restored: Some(core.time),
                    ..TimeFloor::default()
                };
                Ok(Snapshot::new(self.guid, self.edition.version, core, floor))
            }
            Err(e) => Err(self.fail(func, &e)),
        }
    }

    /// A decoded state is used only if it is one this FMU could have reached: finite times, every
    /// declared variable finite and within its declared range, and the model's own checks.
    fn check_restored(&self, core: &mut Core<M>) -> Result<(), String> {
        let bad = |what: String| Err(format!("serialized FMU state is inconsistent: {what}"));
        for (what, t) in [
            ("start time", core.start_time),
            ("last successful time", core.last_successful_time),
        ] {
            if !t.is_finite() {
                return bad(format!("{what} is {t}"));
            }
        }
        if let Some(stop) = core.stop_time {
            if stop.is_nan() || stop < core.start_time {
                return bad(format!(
                    "stop time {} s is not after the start time",
                    num(stop)
                ));
            }
        }
        self.state_fits(core.state)
            .map_err(|e| format!("serialized FMU state: {e}"))?;
        let initialized = !matches!(
            core.state,
            MachineState::Instantiated
                | MachineState::InitializationMode
                | MachineState::ConfigurationMode
        );
        // An error enters `error` (FMI 2.0) or Terminated (FMI 3.0) from any state, initialized
        // or not.
        let after_error = core.state == self.edition.error_state;
        if core.initialized != initialized && !after_error {
            return bad(format!(
                "state {} contradicts the initialization flag",
                self.edition.state_name(core.state)
            ));
        }
        for v in &self.vars {
            match &v.access {
                Access::Real(get, _) => {
                    let x = get(&core.model);
                    if !x.is_finite() {
                        return bad(format!("{} is {x}", v.name));
                    }
                    if !v.in_range(x) {
                        return bad(format!("{} = {} is outside its range", v.name, num(x)));
                    }
                }
                Access::Enumeration(t, get, _) => {
                    let n = get(&core.model);
                    if n < 1 || n as usize > t.items.len() {
                        return bad(format!("{} = {n} is not an item of {}", v.name, t.name));
                    }
                }
                Access::Integer(get, _) => {
                    let n = get(&core.model) as f64;
                    if !v.in_range(n) {
                        return bad(format!("{} = {n} is outside its range", v.name));
                    }
                }
                Access::Boolean(..) | Access::String(..) => {}
            }
        }
        core.model
            .validate_restored(core.initialized)
            .map_err(|e| format!("serialized FMU state is inconsistent: {e}"))
    }
}
