//! Neighbour search.
