//! The interface an instance was created for — Model Exchange or Co-Simulation — as both FMI
//! standards know it. What each standard adds (FMI 2.0's `fmi2Type` values, the states an
//! instance of the interface can be in) lives beside that standard's state table
//! (`fmi2/state.rs`).

use std::fmt;

/// The interface an instance was created for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl Interface {
    /// The interface's code in a serialized FMU state (0 Model Exchange, 1 Co-Simulation: the
    /// `fmi2Type` values, kept for every standard so that the format does not depend on one).
    pub const fn code(self) -> u8 {
        match self {
            Interface::ModelExchange => 0,
            Interface::CoSimulation => 1,
        }
    }

    /// The interface of a serialized code.
    pub const fn from_code(code: u8) -> Option<Interface> {
        match code {
            0 => Some(Interface::ModelExchange),
            1 => Some(Interface::CoSimulation),
            _ => None,
        }
    }

    /// The name used in messages ("Model Exchange", "Co-Simulation").
    pub const fn name(self) -> &'static str {
        match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        }
    }
}

impl fmt::Display for Interface {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
