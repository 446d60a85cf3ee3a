//! Particle storage.
