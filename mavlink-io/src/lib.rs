//! MAVLink on the wire: endpoints, framing, lockstep bookkeeping.
