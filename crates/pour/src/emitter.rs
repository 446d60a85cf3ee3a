//! Liquid sources.
