//! Mesh writers (OBJ, PLY).
