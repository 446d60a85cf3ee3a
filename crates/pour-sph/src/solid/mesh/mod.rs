//! Closed triangle meshes as solids (to be written).
