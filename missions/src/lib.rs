//! The mission model in its own types (not MAVLink's); file formats come later.
