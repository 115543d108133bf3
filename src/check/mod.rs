//! The static checker.
