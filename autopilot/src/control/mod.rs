//! Cascaded control and allocation.
