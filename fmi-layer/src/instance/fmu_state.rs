//! FMU states, for both standards: get, set and free (opaque handles into the instance's own
//! table, never pointers) and their serialization (`serialize.rs`).

use super::*;

impl<M: Model, S: Standard> Instance<M, S> {
    pub(crate) fn require(flag: bool, capability: &str) -> Result<(), String> {
        if flag {
            Ok(())
        } else {
            Err(format!("not supported (capability {capability} is false)"))
        }
    }

    /// The capability of getting and setting FMU states.
    fn can_get_and_set() -> Result<(), String> {
        Self::require(
            M::INFO.capabilities.can_get_and_set_fmu_state,
            S::CAN_GET_AND_SET_FMU_STATE,
        )
    }

    /// The capability of serializing FMU states.
    fn can_serialize() -> Result<(), String> {
        Self::require(
            M::INFO.capabilities.can_serialize_fmu_state,
            S::CAN_SERIALIZE_FMU_STATE,
        )
    }

    /// Why `serializedState[]` did not reach the instance: NULL, or a size above
    /// [`MAX_ELEMENTS`] bytes (far more than any state of this layer's FMUs).
    fn no_state_buffer() -> String {
        format!("serializedState[] is NULL (or size is over {MAX_ELEMENTS} bytes, more than any state of this FMU)")
    }

    /// The `FMUState*` argument, which must not be NULL.
    fn pointer(state: Option<&mut FmuStateHandle>) -> Result<&mut FmuStateHandle, String> {
        state.ok_or_else(|| {
            format!(
                "FMUstate is NULL (a pointer to an {} is required)",
                S::FMU_STATE_TYPE
            )
        })
    }

    pub(super) fn known(&self, handle: FmuStateHandle) -> Result<&Snapshot<M, S>, String> {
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
        snapshot: Snapshot<M, S>,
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

    /// `GetFMUState`.
    pub(crate) fn save_state(
        &mut self,
        call: S::Call,
        state: Option<&mut FmuStateHandle>,
    ) -> Status {
        self.run(call, String::new, |inst| {
            Self::can_get_and_set()?;
            let handle = Self::pointer(state)?;
            let snapshot = inst.now.clone();
            inst.store(handle, snapshot)?;
            Ok(Done::Ok)
        })
    }

    /// `SetFMUState`: values, model, time, experiment and state machine as saved.
    pub(crate) fn restore_state(&mut self, call: S::Call, state: FmuStateHandle) -> Status {
        self.run(
            call,
            || format!("FMUstate = {state:#x}"),
            |inst| {
                Self::can_get_and_set()?;
                inst.now = inst.known(state)?.clone();
                inst.probe = None;
                Ok(Done::Ok)
            },
        )
    }

    /// `FreeFMUState` (`*FMUstate == NULL` is ignored).
    pub(crate) fn free_state(
        &mut self,
        call: S::Call,
        state: Option<&mut FmuStateHandle>,
    ) -> Status {
        self.run(call, String::new, |inst| {
            Self::can_get_and_set()?;
            let handle = Self::pointer(state)?;
            if *handle != 0 {
                inst.known(*handle)?;
                inst.saved.remove(handle);
                *handle = 0;
            }
            Ok(Done::Ok)
        })
    }

    /// `SerializedFMUStateSize`.
    pub(crate) fn state_size(
        &mut self,
        call: S::Call,
        state: FmuStateHandle,
        size: Option<&mut usize>,
    ) -> Status {
        self.run(
            call,
            || format!("FMUstate = {state:#x}"),
            |inst| {
                Self::can_serialize()?;
                let size = size.ok_or("size is NULL")?;
                *size = serialize::serialize(inst.known(state)?).len();
                Ok(Done::Ok)
            },
        )
    }

    /// `SerializeFMUState`: `out` must have exactly the size from `SerializedFMUStateSize`.
    pub(crate) fn serialize_state(
        &mut self,
        call: S::Call,
        state: FmuStateHandle,
        out: Option<&mut [u8]>,
    ) -> Status {
        let size = out.as_ref().map(|o| o.len());
        self.run(
            call,
            || format!("FMUstate = {state:#x}, size = {size:?}"),
            |inst| {
                Self::can_serialize()?;
                let bytes = serialize::serialize(inst.known(state)?);
                let out = out.ok_or_else(Self::no_state_buffer)?;
                if out.len() != bytes.len() {
                    return Err(format!(
                        "size = {} but the serialized state has {} bytes (ask {})",
                        out.len(),
                        bytes.len(),
                        S::SERIALIZED_FMU_STATE_SIZE
                    ));
                }
                out.copy_from_slice(&bytes);
                Ok(Done::Ok)
            },
        )
    }

    /// `DeserializeFMUState`: refuses truncated, corrupted and foreign buffers.
    pub(crate) fn deserialize_state(
        &mut self,
        call: S::Call,
        bytes: Option<&[u8]>,
        state: Option<&mut FmuStateHandle>,
    ) -> Status {
        self.run(
            call,
            || format!("size = {:?}", bytes.map(|b| b.len())),
            |inst| {
                Self::can_serialize()?;
                let bytes = bytes.ok_or_else(Self::no_state_buffer)?;
                let handle = Self::pointer(state)?;
                let snapshot = serialize::deserialize::<M, S::State>(bytes)
                    .map_err(|e| format!("serialized state refused: {e}"))?;
                if snapshot.interface != inst.interface {
                    return Err(format!(
                        "serialized state refused: it was taken from a {} instance, this instance was created for {}",
                        snapshot.interface,
                        S::interface_name(inst.interface)
                    ));
                }
                inst.store(handle, snapshot)?;
                Ok(Done::Ok)
            },
        )
    }
}
