//! The text tables a person reads at a terminal, one module per command: every table the
//! command line prints is drawn here, from the answers' typed values (never from their JSON),
//! with the settings in messages spelled the door's way ([`crate::spelling::Spelling`]).

pub mod surrogate;
