//! The pump's physics from the generated model: the motion of every part along a
//! trajectory ([`kinematics`]), the valve plate's port areas ([`valve_plate`]), the
//! hydraulics as a system of states ([`hydraulics`]), the reaction solve and the
//! balances that check it ([`reactions`]), and the free coordinates' equations of
//! motion and the yoke's controller ([`dynamics`]).

pub mod dynamics;
pub mod hydraulics;
pub mod kinematics;
pub mod reactions;
pub mod valve_plate;
