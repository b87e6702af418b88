//! What the physics is given: the pump's parameters ([`params`]) and the drives and
//! drive laws as expressions in time ([`drive`]).

pub mod drive;
pub mod params;
