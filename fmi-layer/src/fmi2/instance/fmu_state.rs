//! FMU states: `fmi2GetFMUstate`, `fmi2SetFMUstate`, `fmi2FreeFMUstate` (opaque handles into
//! the instance's own table, never pointers) and their serialization (`serialize.rs`).

use super::*;

impl<M: Model> Instance<M> {
    pub(super) fn require(flag: bool, capability: &str) -> Result<(), String> {
        if flag {
            Ok(())
        } else {
            Err(format!("not supported (capability {capability} is false)"))
        }
    }

    pub(super) fn known(&self, handle: FmuStateHandle) -> Result<&Snapshot<M>, String> {
        if handle == 0 {
            return Err("FMUstate is NULL".into());
        }
        self.saved.get(&handle).ok_or_else(|| {
            format!("FMUstate {handle:#x} is not a live FMU state of this instance (already freed, or of another instance)")
        })
    }

    /// Store `snapshot` under `*handle` (a new handle if `*handle` is NULL, else overwrite
    /// the existing one, as fmi2GetFMUstate and fmi2DeSerializeFMUstate allow).
    pub(super) fn store(
        &mut self,
        handle: &mut FmuStateHandle,
        snapshot: Snapshot<M>,
    ) -> Result<(), String> {
        if *handle != 0 {
            self.known(*handle)?;
        } else {
            *handle = loop {
                self.handles_issued += 1;
                let h = self
                    .handle_salt
                    .wrapping_add(self.handles_issued.wrapping_mul(0x9e37_79b9_7f4a_7c15))
                    as FmuStateHandle;
                if h != 0 {
                    break h;
                }
            };
        }
        self.saved.insert(*handle, snapshot);
        Ok(())
    }

    /// `fmi2GetFMUstate`.
    pub fn get_fmu_state(&mut self, state: Option<&mut FmuStateHandle>) -> Status {
        self.run(Call::GetFmuState, String::new, |inst| {
            Self::require(
                M::INFO.capabilities.can_get_and_set_fmu_state,
                "canGetAndSetFMUstate",
            )?;
            let handle =
                state.ok_or("FMUstate is NULL (a pointer to an fmi2FMUstate is required)")?;
            let snapshot = inst.now.clone();
            inst.store(handle, snapshot)?;
            Ok(Done::Ok)
        })
    }

    /// `fmi2SetFMUstate`: values, model, time, experiment and state machine as saved.
    pub fn set_fmu_state(&mut self, state: FmuStateHandle) -> Status {
        self.run(
            Call::SetFmuState,
            || format!("FMUstate = {state:#x}"),
            |inst| {
                Self::require(
                    M::INFO.capabilities.can_get_and_set_fmu_state,
                    "canGetAndSetFMUstate",
                )?;
                inst.now = inst.known(state)?.clone();
                inst.probe = None;
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi2FreeFMUstate` (`*FMUstate == NULL` is ignored).
    pub fn free_fmu_state(&mut self, state: Option<&mut FmuStateHandle>) -> Status {
        self.run(Call::FreeFmuState, String::new, |inst| {
            Self::require(
                M::INFO.capabilities.can_get_and_set_fmu_state,
                "canGetAndSetFMUstate",
            )?;
            let handle =
                state.ok_or("FMUstate is NULL (a pointer to an fmi2FMUstate is required)")?;
            if *handle != 0 {
                inst.known(*handle)?;
                inst.saved.remove(handle);
                *handle = 0;
            }
            Ok(Done::Ok)
        })
    }

    /// `fmi2SerializedFMUstateSize`.
    pub fn serialized_fmu_state_size(
        &mut self,
        state: FmuStateHandle,
        size: Option<&mut usize>,
    ) -> Status {
        self.run(
            Call::SerializedFmuStateSize,
            || format!("FMUstate = {state:#x}"),
            |inst| {
                Self::require(
                    M::INFO.capabilities.can_serialize_fmu_state,
                    "canSerializeFMUstate",
                )?;
                let size = size.ok_or("size is NULL")?;
                *size = serialize::serialize(inst.known(state)?).len();
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi2SerializeFMUstate`: `out` must have exactly the size from
    /// `fmi2SerializedFMUstateSize`.
    pub fn serialize_fmu_state(&mut self, state: FmuStateHandle, out: Option<&mut [u8]>) -> Status {
        let size = out.as_ref().map(|o| o.len());
        self.run(
            Call::SerializeFmuState,
            || format!("FMUstate = {state:#x}, size = {size:?}"),
            |inst| {
                Self::require(M::INFO.capabilities.can_serialize_fmu_state, "canSerializeFMUstate")?;
                let bytes = serialize::serialize(inst.known(state)?);
                let out = out.ok_or("serializedState[] is NULL")?;
                if out.len() != bytes.len() {
                    return Err(format!(
                        "size = {} but the serialized state has {} bytes (ask fmi2SerializedFMUstateSize)",
                        out.len(),
                        bytes.len()
                    ));
                }
                out.copy_from_slice(&bytes);
                Ok(Done::Ok)
            },
        )
    }

    /// `fmi2DeSerializeFMUstate`: refuses truncated, corrupted and foreign buffers.
    pub fn deserialize_fmu_state(
        &mut self,
        bytes: Option<&[u8]>,
        state: Option<&mut FmuStateHandle>,
    ) -> Status {
        self.run(
            Call::DeSerializeFmuState,
            || format!("size = {:?}", bytes.map(|b| b.len())),
            |inst| {
                Self::require(
                    M::INFO.capabilities.can_serialize_fmu_state,
                    "canSerializeFMUstate",
                )?;
                let bytes = bytes.ok_or("serializedState[] is NULL")?;
                let handle =
                    state.ok_or("FMUstate is NULL (a pointer to an fmi2FMUstate is required)")?;
                let snapshot = serialize::deserialize::<M, State>(bytes)
                    .map_err(|e| format!("serialized state refused: {e}"))?;
                if snapshot.interface != inst.interface {
                    return Err(format!(
                        "serialized state refused: it was taken from a {} instance, this instance was created for {} (fmuType = {})",
                        snapshot.interface,
                        inst.interface,
                        inst.interface.type_name()
                    ));
                }
                inst.store(handle, snapshot)?;
                Ok(Done::Ok)
            },
        )
    }
}
