//! Virtual experiments on the contact dynamics with closed-form expectations.

pub mod incline;
