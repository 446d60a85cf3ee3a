//! Reading particle positions from PLY and legacy VTK files.
