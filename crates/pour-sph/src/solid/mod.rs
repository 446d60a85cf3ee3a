//! Solids: the containers, the floor and the walls a scene holds, each a shape in its own
//! frame, placed and moved by a motion.

pub mod mesh;
