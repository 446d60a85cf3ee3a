//! Marching cubes (Lorensen & Cline 1987) on one block of the sparse grid, and the
//! stitching of the blocks' pieces into one welded mesh.
//!
//! Each grid edge gets exactly one vertex, made by the block that owns the edge: the
//! block holding the edge's lower end point among its own `BLOCK_CELLS³` points (the
//! points on a block's upper faces belong to the next block). A cube that uses an edge
//! owned by a neighbouring block refers to it by (neighbour direction, edge id), and the
//! reference is resolved once every block's vertices are numbered. Blocks are numbered in
//! ascending key order, so the mesh does not depend on how the work was scheduled.
//!
//! A vertex is kept at least [`EDGE_T_MIN`] of its edge away from the edge's ends, so no
//! two vertices coincide, even where the field is exactly zero on grid points (on a wall).

use super::field::{BLOCK_CELLS, BLOCK_POINTS, block_coords, block_key};
use super::tables::{CASES, EDGE_GRID};
use crate::math::Vec3;
use rayon::prelude::*;

const B: usize = BLOCK_CELLS as usize;
const NP: usize = BLOCK_POINTS;
/// Number of edges a block owns (three per owned point).
pub const OWNED_EDGES: usize = 3 * B * B * B;
/// Nearest a vertex comes to either end of its edge, as a fraction of the edge.
///
/// A value at or next to 0 (exactly 0 on grid points on a wall, where the field is
/// clipped to `sdf / h`) would put the vertices of every crossed edge at that grid point
/// on the point itself: several vertices at one position and triangles of zero area
/// between them. Kept this far inside its edge, every vertex has a position of its own
/// (vertices on different edges are at least this fraction of a cell apart) and no
/// triangle is flat (three points inside three edges of a cube that are not all on one
/// face are never collinear, and the table has no triangle on one face), so nothing needs
/// welding. The vertex moves by at most 1/256 of a cell.
pub const EDGE_T_MIN: f32 = 1.0 / 256.0;
/// Marks a triangle corner that refers to a neighbour block's edge.
const FOREIGN: u32 = 1 << 31;

/// The part of the surface found in one block.
#[derive(Debug, Default)]
pub struct BlockMesh {
    /// The block's key.
    pub key: u64,
    /// Owned edge ids (`3 · point + axis`) that carry a vertex, ascending; vertex `i` of
    /// the block lies on edge `edge_ids[i]`.
    pub edge_ids: Vec<u16>,
    /// Vertex positions (m).
    pub vertices: Vec<Vec3>,
    /// Triangles: a block-local vertex index, or `FOREIGN | direction << 16 | edge id`
    /// for an edge owned by the neighbour at offset `direction` (bit 0: +x, 1: +y, 2: +z).
    pub triangles: Vec<[u32; 3]>,
}

#[inline]
fn point_index(i: usize, j: usize, k: usize) -> usize {
    (k * NP + j) * NP + i
}

#[inline]
fn edge_id(i: usize, j: usize, k: usize, axis: usize) -> usize {
    ((k * B + j) * B + i) * 3 + axis
}

/// Bit `i` of a row's mask: point `i` of the row is inside (value `> 0`).
type RowMask = u32;
/// A row's mask with all `BLOCK_POINTS` points inside.
const FULL_ROW: RowMask = (1 << NP) - 1;

/// Polygonises block `key` from its sampled values (`> 0` is inside). `edge_map` is
/// scratch space of [`OWNED_EDGES`] entries; its contents on entry do not matter.
///
/// The inside/outside signs are first packed into one bit mask per row of points along
/// x, so rows of cubes whose four corner rows are all inside or all outside are skipped
/// whole, and sign changes along an edge are found with bit operations.
pub fn polygonise_block(key: u64, values: &[f32], cell_m: f32, edge_map: &mut [u32]) -> BlockMesh {
    let mut mesh = BlockMesh {
        key,
        ..BlockMesh::default()
    };
    let mut masks = [[0 as RowMask; NP]; NP];
    for (row_masks, plane) in masks.iter_mut().zip(values.chunks_exact(NP * NP)) {
        for (mask, row) in row_masks.iter_mut().zip(plane.chunks_exact(NP)) {
            *mask = row
                .iter()
                .enumerate()
                .fold(0, |m, (i, &v)| m | RowMask::from(v > 0.0) << i);
        }
    }
    let flat = masks.as_flattened();
    if flat.iter().all(|&m| m == FULL_ROW) || flat.iter().all(|&m| m == 0) {
        return mesh;
    }
    let base = block_coords(key).map(|v| (v * BLOCK_CELLS) as f32);
    let strides = [1, NP, NP * NP];
    let owned = (1 << B) - 1;
    // Vertices on owned edges, in ascending edge id (i, then axis, within a row).
    for k in 0..B {
        for j in 0..B {
            let m = masks[k][j];
            let changes = [m ^ (m >> 1), m ^ masks[k][j + 1], m ^ masks[k + 1][j]];
            let mut any = (changes[0] | changes[1] | changes[2]) & owned;
            while any != 0 {
                let i = any.trailing_zeros() as usize;
                any &= any - 1;
                let p = point_index(i, j, k);
                let va = values[p];
                for (axis, &stride) in strides.iter().enumerate() {
                    if changes[axis] >> i & 1 == 0 {
                        continue;
                    }
                    let vb = values[p + stride];
                    let t = (va / (va - vb)).clamp(EDGE_T_MIN, 1.0 - EDGE_T_MIN);
                    let mut g =
                        Vec3::new(base[0] + i as f32, base[1] + j as f32, base[2] + k as f32);
                    g[axis] += t;
                    let e = edge_id(i, j, k, axis);
                    edge_map[e] = mesh.vertices.len() as u32;
                    mesh.edge_ids.push(e as u16);
                    mesh.vertices.push(g * cell_m);
                }
            }
        }
    }
    // Triangles, cube by cube.
    let cases = &*CASES;
    for k in 0..B {
        for j in 0..B {
            let rows = [
                masks[k][j],
                masks[k][j + 1],
                masks[k + 1][j],
                masks[k + 1][j + 1],
            ];
            if rows.iter().all(|&m| m == FULL_ROW) || rows.iter().all(|&m| m == 0) {
                continue;
            }
            // Bit n of the case index is corner n of `tables::CORNERS` (x, y, z offsets):
            // rows m_yz, bit i + x.
            let [m00, m10, m01, m11] = rows;
            for i in 0..B {
                let bit = |m: RowMask, dx: usize| (m >> (i + dx) & 1) as usize;
                let index = bit(m00, 0)
                    | bit(m00, 1) << 1
                    | bit(m10, 1) << 2
                    | bit(m10, 0) << 3
                    | bit(m01, 0) << 4
                    | bit(m01, 1) << 5
                    | bit(m11, 1) << 6
                    | bit(m11, 0) << 7;
                if index == 0 || index == 255 {
                    continue;
                }
                for tri in cases[index].triangles() {
                    let corner = |e: u8| -> u32 {
                        let (off, axis) = EDGE_GRID[e as usize];
                        let l = [
                            i + off[0] as usize,
                            j + off[1] as usize,
                            k + off[2] as usize,
                        ];
                        let dir = (l[0] == B) as u32
                            | ((l[1] == B) as u32) << 1
                            | ((l[2] == B) as u32) << 2;
                        if dir == 0 {
                            edge_map[edge_id(l[0], l[1], l[2], axis as usize)]
                        } else {
                            let l = l.map(|v| v % B);
                            FOREIGN | dir << 16 | edge_id(l[0], l[1], l[2], axis as usize) as u32
                        }
                    };
                    mesh.triangles
                        .push([corner(tri[0]), corner(tri[1]), corner(tri[2])]);
                }
            }
        }
    }
    mesh
}

/// Joins the blocks' pieces (ascending key order, empty blocks allowed) into one vertex
/// list and one triangle list with global indices.
pub fn stitch(blocks: Vec<BlockMesh>) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    // A block may have triangles but no vertices of its own (all on edges it does not own).
    let blocks: Vec<BlockMesh> = blocks
        .into_iter()
        .filter(|b| !(b.vertices.is_empty() && b.triangles.is_empty()))
        .collect();
    let keys: Vec<u64> = blocks.iter().map(|b| b.key).collect();
    let mut offsets = Vec::with_capacity(blocks.len());
    let mut total = 0u32;
    for b in &blocks {
        offsets.push(total);
        total += b.vertices.len() as u32;
    }
    let triangles: Vec<Vec<[u32; 3]>> = blocks
        .par_iter()
        .zip(&offsets)
        .map(|(block, &offset)| {
            let c = block_coords(block.key);
            let mut neighbours = [None; 8];
            for (dir, slot) in neighbours.iter_mut().enumerate().skip(1) {
                let d = [dir & 1, (dir >> 1) & 1, (dir >> 2) & 1].map(|v| v as i32);
                let nkey = block_key([c[0] + d[0], c[1] + d[1], c[2] + d[2]]);
                *slot = keys.binary_search(&nkey).ok();
            }
            let resolve = |r: u32| -> Option<u32> {
                if r & FOREIGN == 0 {
                    return Some(offset + r);
                }
                let dir = ((r >> 16) & 7) as usize;
                let edge = (r & 0xFFFF) as u16;
                let nb = neighbours[dir]?;
                let pos = blocks[nb].edge_ids.binary_search(&edge).ok()?;
                Some(offsets[nb] + pos as u32)
            };
            block
                .triangles
                .iter()
                .filter_map(|t| {
                    let resolved = [resolve(t[0])?, resolve(t[1])?, resolve(t[2])?];
                    Some(resolved)
                })
                .collect()
        })
        .collect();
    let mut vertices = Vec::with_capacity(total as usize);
    for b in &blocks {
        vertices.extend_from_slice(&b.vertices);
    }
    (vertices, triangles.concat())
}
