//! Headless renderer for pour (being written).
