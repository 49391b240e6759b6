//! Parameters: the checks of a value and their error ([`check`]), units with their SI
//! dimensions ([`mod@unit`]), the allowed values of a number ([`range`]), and the declaration that states a parameter's key, unit, range and
//! meaning once ([`declaration`]), from which a block's validation, its parameter-file comments
//! and every front end's description of it are made.

pub mod check;
pub mod declaration;
pub mod range;
pub mod unit;

pub use check::{
    ParameterError, check_finite, check_in_left_open, check_non_negative, check_plausible,
    check_positive,
};
pub use declaration::{Access, Declaration, Field, Kind, Section};
pub use range::{Range, Rule};
pub use unit::{Dimension, Unit};

pub use check::exact;
