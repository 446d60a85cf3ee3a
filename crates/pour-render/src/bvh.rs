//! A bounding volume hierarchy over boxes: built binary by the binned surface-area
//! heuristic (Wald 2007), then collapsed to four children per node (Dammertz et al.
//! 2008), whose boxes one SIMD pass tests together: half the depth of the binary tree,
//! and most of a traversal's work done four at a time.

use glam::{Vec3, Vec4};

/// Most primitives in a leaf.
const LEAF_SIZE: usize = 2;
/// Candidate split planes per axis and node.
const BINS: usize = 12;
/// Entries of a traversal's stack: each level of the tree pushes at most three more
/// than it pops. Deeper trees (from degenerate input) lose what does not fit.
const STACK: usize = 64;

/// A node of the binary tree, as built.
#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first primitive in `order`; interior: index of the left child (the right
    /// child follows it).
    first: u32,
    /// Primitives in a leaf; 0 for an interior node.
    count: u32,
}

/// A node of the four-wide tree: its children's boxes side by side, on exactly two
/// cache lines.
#[derive(Clone, Copy, Debug)]
#[repr(align(64))]
struct Wide {
    /// Lowest x, y, z, then highest x, y, z of the four children. An empty slot has
    /// lowest +∞ and highest −∞, which no ray meets and no point is near.
    bounds: [Vec4; 6],
    /// Interior child: its index in `wide`; leaf: its first primitive in `order`.
    child: [u32; 4],
    /// Primitives of a leaf child; 0 for an interior child.
    count: [u32; 4],
}

impl Wide {
    const EMPTY: Wide = Wide {
        bounds: [
            Vec4::INFINITY,
            Vec4::INFINITY,
            Vec4::INFINITY,
            Vec4::NEG_INFINITY,
            Vec4::NEG_INFINITY,
            Vec4::NEG_INFINITY,
        ],
        child: [0; 4],
        count: [0; 4],
    };

    fn set(&mut self, lane: usize, n: &Node, child: u32) {
        for axis in 0..3 {
            self.bounds[axis][lane] = n.min[axis];
            self.bounds[axis + 3][lane] = n.max[axis];
        }
        self.child[lane] = child;
        self.count[lane] = n.count;
    }
}

/// A ray set up for the four-wide box test.
struct WideRay {
    origin: [Vec4; 3],
    inv: [Vec4; 3],
    /// Per axis, the index in `Wide::bounds` of the face the ray meets first.
    near: [usize; 3],
}

impl WideRay {
    fn new(o: Vec3, d: Vec3) -> WideRay {
        // Finite: an infinite reciprocal would make 0·∞ = NaN for a ray in the plane
        // of a face, parallel to it; ±10³⁰ still sends every other offset far away.
        let inv = d.recip().clamp(Vec3::splat(-1e30), Vec3::splat(1e30));
        WideRay {
            origin: [0, 1, 2].map(|a| Vec4::splat(o[a])),
            inv: [0, 1, 2].map(|a| Vec4::splat(inv[a])),
            near: [0, 1, 2].map(|a| if inv[a] >= 0.0 { a } else { a + 3 }),
        }
    }

    /// Where the ray enters each child's box, and a bit mask of the boxes it meets
    /// before `t_max` (slab test, Kay & Kajiya 1986).
    #[inline(always)]
    fn test(&self, w: &Wide, t_max: f32) -> (Vec4, u32) {
        let slab = |a: usize| {
            let n = self.near[a];
            let f = if n < 3 { n + 3 } else { n - 3 };
            (
                (w.bounds[n] - self.origin[a]) * self.inv[a],
                (w.bounds[f] - self.origin[a]) * self.inv[a],
            )
        };
        let ((x0, x1), (y0, y1), (z0, z1)) = (slab(0), slab(1), slab(2));
        let t0 = x0.max(y0).max(z0).max(Vec4::ZERO);
        let t1 = x1.min(y1).min(z1).min(Vec4::splat(t_max));
        (t0, t0.cmple(t1).bitmask())
    }

    /// As [`WideRay::test`] without an end, for the boxes grown by `pad` on every side.
    #[inline(always)]
    fn test_padded(&self, w: &Wide, pad: Vec4) -> u32 {
        let slab = |a: usize| {
            let n = self.near[a];
            let (lo, hi) = if n < 3 {
                (w.bounds[n] - pad, w.bounds[n + 3] + pad)
            } else {
                (w.bounds[n] + pad, w.bounds[n - 3] - pad)
            };
            (
                (lo - self.origin[a]) * self.inv[a],
                (hi - self.origin[a]) * self.inv[a],
            )
        };
        let ((x0, x1), (y0, y1), (z0, z1)) = (slab(0), slab(1), slab(2));
        let t0 = x0.max(y0).max(z0).max(Vec4::ZERO);
        let t1 = x1.min(y1).min(z1);
        t0.cmple(t1).bitmask()
    }
}

/// A BVH over primitives given by their boxes; `order` lists primitives leaf by leaf.
#[derive(Clone, Debug, Default)]
pub(crate) struct Bvh {
    /// The binary tree, for building and joining trees.
    nodes: Vec<Node>,
    /// The four-wide tree, for queries; its root is `wide[0]`.
    wide: Vec<Wide>,
    order: Vec<u32>,
}

fn area(min: Vec3, max: Vec3) -> f32 {
    let e = (max - min).max(Vec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

impl Bvh {
    /// Builds over the boxes `(min, max)`; the caller has dropped non-finite ones.
    pub(crate) fn build(boxes: &[(Vec3, Vec3)]) -> Bvh {
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 1),
            wide: Vec::new(),
            order: (0..boxes.len() as u32).collect(),
        };
        if boxes.is_empty() {
            return bvh;
        }
        let centres: Vec<Vec3> = boxes.iter().map(|(a, b)| 0.5 * (*a + *b)).collect();
        bvh.nodes.push(Node {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
            first: 0,
            count: 0,
        });
        // An explicit stack rather than recursion: degenerate inputs cannot overflow it.
        let mut stack = vec![(0usize, 0usize, boxes.len())];
        while let Some((node, start, end)) = stack.pop() {
            let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            let (mut cmin, mut cmax) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            for &i in &bvh.order[start..end] {
                let (a, b) = boxes[i as usize];
                min = min.min(a);
                max = max.max(b);
                cmin = cmin.min(centres[i as usize]);
                cmax = cmax.max(centres[i as usize]);
            }
            let n = end - start;
            let leaf = Node {
                min,
                max,
                first: start as u32,
                count: n as u32,
            };
            let split = if n <= LEAF_SIZE {
                None
            } else {
                best_split(&bvh.order[start..end], boxes, &centres, cmin, cmax)
            };
            let Some((axis, plane)) = split else {
                bvh.nodes[node] = leaf;
                continue;
            };
            let slice = &mut bvh.order[start..end];
            let mut mid = 0;
            for j in 0..slice.len() {
                if centres[slice[j] as usize][axis] < plane {
                    slice.swap(j, mid);
                    mid += 1;
                }
            }
            if mid == 0 || mid == n {
                bvh.nodes[node] = leaf;
                continue;
            }
            let left = bvh.nodes.len();
            bvh.nodes.push(leaf);
            bvh.nodes.push(leaf);
            bvh.nodes[node] = Node {
                min,
                max,
                first: left as u32,
                count: 0,
            };
            stack.push((left + 1, start + mid, end));
            stack.push((left, start, start + mid));
        }
        bvh.widen();
        bvh
    }

    /// The box around all primitives (`None` without any).
    pub(crate) fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.nodes.first().map(|n| (n.min, n.max))
    }

    /// One hierarchy over several built apart (e.g. in parallel), whose primitives are
    /// numbered part after part: a small top tree over the parts' roots, split at the
    /// median centre along the widest axis, with the parts' trees below it unchanged.
    pub(crate) fn combine(parts: &[&Bvh]) -> Bvh {
        let parts: Vec<&Bvh> = parts
            .iter()
            .copied()
            .filter(|p| !p.nodes.is_empty())
            .collect();
        let mut out = Bvh::default();
        if parts.is_empty() {
            return out;
        }
        // A binary tree over k leaves has 2k − 1 nodes; the parts' nodes follow.
        let top = 2 * parts.len() - 1;
        out.nodes = vec![parts[0].nodes[0]; top];
        let mut offsets = Vec::with_capacity(parts.len());
        let (mut nodes, mut prims) = (top as u32, 0u32);
        for p in &parts {
            offsets.push((nodes, prims));
            out.order.extend(p.order.iter().map(|&k| k + prims));
            nodes += p.nodes.len() as u32;
            prims += p.order.len() as u32;
        }
        let shift = |n: Node, (nodes, prims): (u32, u32)| Node {
            first: n.first + if n.count > 0 { prims } else { nodes },
            ..n
        };
        for (p, &off) in parts.iter().zip(&offsets) {
            out.nodes.extend(p.nodes.iter().map(|&n| shift(n, off)));
        }
        let mut next = 1usize;
        let mut stack = vec![(0usize, (0..parts.len()).collect::<Vec<usize>>())];
        while let Some((slot, mut set)) = stack.pop() {
            if let [i] = set[..] {
                out.nodes[slot] = shift(parts[i].nodes[0], offsets[i]);
                continue;
            }
            let centre = |i: usize| 0.5 * (parts[i].nodes[0].min + parts[i].nodes[0].max);
            let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            let (mut cmin, mut cmax) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            for &i in &set {
                min = min.min(parts[i].nodes[0].min);
                max = max.max(parts[i].nodes[0].max);
                cmin = cmin.min(centre(i));
                cmax = cmax.max(centre(i));
            }
            let e = cmax - cmin;
            let axis = if e.x >= e.y && e.x >= e.z {
                0
            } else if e.y >= e.z {
                1
            } else {
                2
            };
            set.sort_by(|&a, &b| centre(a)[axis].total_cmp(&centre(b)[axis]).then(a.cmp(&b)));
            let right = set.split_off(set.len() / 2);
            out.nodes[slot] = Node {
                min,
                max,
                first: next as u32,
                count: 0,
            };
            stack.push((next, set));
            stack.push((next + 1, right));
            next += 2;
        }
        out.widen();
        out
    }

    /// Renumbers the primitives in leaf order, so that leaves index arrays reordered by
    /// the returned permutation directly; returns the old index of each new one.
    pub(crate) fn take_leaf_order(&mut self) -> Vec<u32> {
        let order = std::mem::take(&mut self.order);
        self.order = (0..order.len() as u32).collect();
        order
    }

    /// Collapses the binary tree into `wide`: each wide node takes a binary node's
    /// children and opens the largest interior one among them until it has four.
    fn widen(&mut self) {
        self.wide.clear();
        let Some(root) = self.nodes.first().copied() else {
            return;
        };
        self.wide.push(Wide::EMPTY);
        if root.count > 0 {
            self.wide[0].set(0, &root, root.first);
            return;
        }
        let mut stack = vec![(0usize, 0usize)];
        while let Some((binary, slot)) = stack.pop() {
            let first = self.nodes[binary].first as usize;
            let (mut kids, mut n) = ([first, first + 1, 0, 0], 2);
            while n < 4 {
                let open = (0..n)
                    .filter(|&i| self.nodes[kids[i]].count == 0)
                    .max_by(|&a, &b| {
                        let size =
                            |i: usize| area(self.nodes[kids[i]].min, self.nodes[kids[i]].max);
                        size(a).total_cmp(&size(b))
                    });
                let Some(i) = open else { break };
                let left = self.nodes[kids[i]].first as usize;
                kids[i] = left;
                kids[n] = left + 1;
                n += 1;
            }
            let mut w = Wide::EMPTY;
            for (lane, &k) in kids[..n].iter().enumerate() {
                let node = self.nodes[k];
                if node.count > 0 {
                    w.set(lane, &node, node.first);
                } else {
                    let index = self.wide.len();
                    self.wide.push(Wide::EMPTY);
                    w.set(lane, &node, index as u32);
                    stack.push((k, index));
                }
            }
            self.wide[slot] = w;
        }
    }

    /// The nearest primitive hit before `t_max` along `o + t·d`: `hit(primitive,
    /// t_max)` tests one primitive and returns its ray parameter if it is hit nearer
    /// than `t_max`. Returns the primitive and its parameter.
    pub(crate) fn nearest(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        mut hit: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<(u32, f32)> {
        let mut best = None;
        self.traverse(o, d, t_max, |p, t_max| match hit(p, t_max) {
            Some(t) => {
                best = Some((p, t));
                t
            }
            None => t_max,
        });
        best
    }

    /// Visits the primitives in the leaves the ray `o + t·d` meets before `t_max`,
    /// nearer boxes first: `visit(primitive, t_max)` returns the new `t_max`, beyond
    /// which nothing more is visited.
    pub(crate) fn traverse(
        &self,
        o: Vec3,
        d: Vec3,
        mut t_max: f32,
        mut visit: impl FnMut(u32, f32) -> f32,
    ) {
        let Some(root) = self.wide.first() else {
            return;
        };
        let ray = WideRay::new(o, d);
        // Most rays miss the whole mesh: one test, before the stack is set up.
        let (t0, mask) = ray.test(root, t_max);
        if mask == 0 {
            return;
        }
        // Each entry keeps (child, primitives if a leaf, where the ray enters its box),
        // so that boxes behind a hit found after they were pushed are skipped unopened.
        let mut stack = [(0u32, 0u32, 0.0f32); STACK];
        let mut top = push_sorted(&mut stack, 0, root, t0, mask);
        while top > 0 {
            top -= 1;
            let (i, count, t_near) = stack[top];
            if t_near > t_max {
                continue;
            }
            if count > 0 {
                for &p in &self.order[i as usize..(i + count) as usize] {
                    t_max = visit(p, t_max);
                }
                continue;
            }
            let w = &self.wide[i as usize];
            let (t0, mask) = ray.test(w, t_max);
            top = push_sorted(&mut stack, top, w, t0, mask);
        }
    }

    /// Calls `visit(primitive)` for every primitive in a leaf whose box the ray meets
    /// before `t_max`, in no particular order, until `visit` returns `false`.
    pub(crate) fn each(&self, o: Vec3, d: Vec3, t_max: f32, mut visit: impl FnMut(u32) -> bool) {
        let Some(root) = self.wide.first() else {
            return;
        };
        let ray = WideRay::new(o, d);
        let (_, mask) = ray.test(root, t_max);
        if mask == 0 {
            return;
        }
        let mut stack = [(0u32, 0u32); STACK];
        let mut top = 0usize;
        let push = |stack: &mut [(u32, u32); STACK], top: &mut usize, w: &Wide, mask: u32| {
            for lane in 0..4 {
                if mask & (1 << lane) != 0 && *top < STACK {
                    stack[*top] = (w.child[lane], w.count[lane]);
                    *top += 1;
                }
            }
        };
        push(&mut stack, &mut top, root, mask);
        while top > 0 {
            top -= 1;
            let (i, count) = stack[top];
            if count > 0 {
                for &p in &self.order[i as usize..(i + count) as usize] {
                    if !visit(p) {
                        return;
                    }
                }
                continue;
            }
            let w = &self.wide[i as usize];
            let (_, mask) = ray.test(w, t_max);
            push(&mut stack, &mut top, w, mask);
        }
    }

    /// Whether the ray `o + t·d` (`t ≥ 0`) meets the box of some leaf grown by `pad_m`
    /// on every side: a test without primitives that errs only towards `true`. With
    /// `pad_m` far above the rounding of a slab test, a ray that a primitive's own test
    /// hits (from any origin on the same line, whatever its rounding) answers `true`.
    pub(crate) fn meets_leaf(&self, o: Vec3, d: Vec3, pad_m: f32) -> bool {
        let Some(root) = self.wide.first() else {
            return false;
        };
        let ray = WideRay::new(o, d);
        let pad = Vec4::splat(pad_m);
        let mut stack = [0u32; STACK];
        let mut top = 0usize;
        let mut node = root;
        loop {
            let mask = ray.test_padded(node, pad);
            for lane in 0..4 {
                if mask & (1 << lane) == 0 {
                    continue;
                }
                if node.count[lane] > 0 {
                    return true;
                }
                if top < STACK {
                    stack[top] = node.child[lane];
                    top += 1;
                }
            }
            if top == 0 {
                return false;
            }
            top -= 1;
            node = &self.wide[stack[top] as usize];
        }
    }

    /// The least `distance_squared(primitive)` below `limit_squared` (or
    /// `limit_squared`), visiting only boxes nearer than the best found so far divided
    /// by `slack` (≥ 1): the result is at most `slack` times the least.
    pub(crate) fn nearest_point(
        &self,
        p: Vec3,
        limit_squared: f32,
        slack: f32,
        mut distance_squared: impl FnMut(u32) -> f32,
    ) -> f32 {
        let mut best = limit_squared;
        let Some(root) = self.wide.first() else {
            return best;
        };
        let point = [p.x, p.y, p.z].map(Vec4::splat);
        // Squared distances from `p` to the four boxes, scaled by `slack`.
        let near = |w: &Wide| {
            let mut d2 = Vec4::ZERO;
            for (a, &q) in point.iter().enumerate() {
                let e = (w.bounds[a] - q).max(q - w.bounds[a + 3]).max(Vec4::ZERO);
                d2 += e * e;
            }
            d2 * slack
        };
        let d2 = near(root);
        let mut stack = [(0u32, 0u32, 0.0f32); STACK];
        let mut top = push_sorted(
            &mut stack,
            0,
            root,
            d2,
            d2.cmplt(Vec4::splat(best)).bitmask(),
        );
        while top > 0 {
            top -= 1;
            let (i, count, d) = stack[top];
            if d >= best {
                continue;
            }
            if count > 0 {
                for &k in &self.order[i as usize..(i + count) as usize] {
                    best = best.min(distance_squared(k));
                }
                continue;
            }
            let w = &self.wide[i as usize];
            let d2 = near(w);
            top = push_sorted(
                &mut stack,
                top,
                w,
                d2,
                d2.cmplt(Vec4::splat(best)).bitmask(),
            );
        }
        best
    }
}

/// Bits set in each 4-bit mask (the baseline x86-64 target has no `popcnt`).
const BITS: [u8; 16] = [0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4];

/// Pushes the children of `w` in `mask` onto `stack` above `top`, the nearest (least
/// `key`) last so that it is visited first; returns the new top.
#[inline(always)]
fn push_sorted(
    stack: &mut [(u32, u32, f32); STACK],
    mut top: usize,
    w: &Wide,
    key: Vec4,
    mask: u32,
) -> usize {
    let mask = mask & 15;
    let n = BITS[mask as usize] as usize;
    if n == 0 || top + n > STACK {
        return top;
    }
    let keys = key.to_array();
    let entry = |lane: usize| (w.child[lane], w.count[lane], keys[lane]);
    if n == 1 {
        stack[top] = entry(mask.trailing_zeros() as usize);
        return top + 1;
    }
    // The others in lane order, then the nearest: ordering those behind it as well
    // costs more than it saves.
    let mut nearest = mask.trailing_zeros() as usize;
    for lane in nearest + 1..4 {
        if mask & (1 << lane) != 0 && keys[lane] < keys[nearest] {
            nearest = lane;
        }
    }
    for lane in 0..4 {
        if mask & (1 << lane) != 0 && lane != nearest {
            stack[top] = entry(lane);
            top += 1;
        }
    }
    stack[top] = entry(nearest);
    top + 1
}

/// The binned-SAH split `(axis, plane)` of these primitives, if one beats a leaf.
fn best_split(
    prims: &[u32],
    boxes: &[(Vec3, Vec3)],
    centres: &[Vec3],
    cmin: Vec3,
    cmax: Vec3,
) -> Option<(usize, f32)> {
    let mut best: Option<(f32, usize, f32)> = None;
    for axis in 0..3 {
        let (lo, hi) = (cmin[axis], cmax[axis]);
        if (hi - lo).is_nan() || hi - lo <= 1e-9 {
            continue;
        }
        let scale = BINS as f32 / (hi - lo);
        let mut count = [0usize; BINS];
        let mut bmin = [Vec3::INFINITY; BINS];
        let mut bmax = [Vec3::NEG_INFINITY; BINS];
        for &p in prims {
            let b = (((centres[p as usize][axis] - lo) * scale) as usize).min(BINS - 1);
            count[b] += 1;
            bmin[b] = bmin[b].min(boxes[p as usize].0);
            bmax[b] = bmax[b].max(boxes[p as usize].1);
        }
        // Sweep from the right, then from the left, for the cost of each plane.
        let mut right_cost = [0.0f32; BINS];
        let (mut mn, mut mx, mut c) = (Vec3::INFINITY, Vec3::NEG_INFINITY, 0usize);
        for b in (1..BINS).rev() {
            mn = mn.min(bmin[b]);
            mx = mx.max(bmax[b]);
            c += count[b];
            right_cost[b] = if c > 0 { area(mn, mx) * c as f32 } else { 0.0 };
        }
        let (mut mn, mut mx, mut c) = (Vec3::INFINITY, Vec3::NEG_INFINITY, 0usize);
        for b in 0..BINS - 1 {
            mn = mn.min(bmin[b]);
            mx = mx.max(bmax[b]);
            c += count[b];
            if c == 0 || c == prims.len() {
                continue;
            }
            let cost = area(mn, mx) * c as f32 + right_cost[b + 1];
            if best.is_none_or(|(bc, _, _)| cost < bc) {
                best = Some((cost, axis, lo + (b + 1) as f32 / scale));
            }
        }
    }
    best.map(|(_, axis, plane)| (axis, plane))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxes(seed: u32, n: usize) -> Vec<(Vec3, Vec3)> {
        let mut s = seed;
        let mut rnd = || {
            s = s.wrapping_mul(1664525).wrapping_add(1013904223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        };
        (0..n)
            .map(|_| {
                let c = Vec3::new(rnd(), rnd(), rnd());
                let h = 0.03 * Vec3::new(rnd(), rnd(), rnd());
                (c - h, c + h)
            })
            .collect()
    }

    /// Whether the ray meets the box before `t_max`, tested plainly.
    fn meets(o: Vec3, d: Vec3, (lo, hi): (Vec3, Vec3), t_max: f32) -> bool {
        let (a, b) = ((lo - o) / d, (hi - o) / d);
        a.min(b).max_element().max(0.0) <= a.max(b).min_element().min(t_max)
    }

    fn distance_squared(p: Vec3, (lo, hi): (Vec3, Vec3)) -> f32 {
        (lo - p).max(p - hi).max(Vec3::ZERO).length_squared()
    }

    /// The four-wide tree visits every box a ray meets (and the others sharing their
    /// leaves), once each; it finds the nearest box to a point; a tree joined from parts
    /// answers as one built whole.
    #[test]
    fn wide_queries_match_brute_force() {
        let (a, b) = (boxes(7, 300), boxes(11, 200));
        let all: Vec<(Vec3, Vec3)> = a.iter().chain(&b).copied().collect();
        let whole = Bvh::build(&all);
        let joined = Bvh::combine(&[&Bvh::build(&a), &Bvh::build(&b)]);
        let mut s = 99u32;
        let mut rnd = || {
            s = s.wrapping_mul(1664525).wrapping_add(1013904223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        };
        for _ in 0..200 {
            let o = Vec3::new(rnd(), rnd(), rnd()) * 3.0 - 1.0;
            let d = (Vec3::new(rnd(), rnd(), rnd()) - o).normalize();
            let t_max = 0.5 + 2.0 * rnd();
            let mut expected: Vec<u32> = (0..all.len() as u32)
                .filter(|&k| meets(o, d, all[k as usize], t_max))
                .collect();
            expected.sort_unstable();
            for tree in [&whole, &joined] {
                let mut seen = Vec::new();
                tree.each(o, d, t_max, |k| {
                    seen.push(k);
                    true
                });
                seen.sort_unstable();
                let len = seen.len();
                seen.dedup();
                assert_eq!(seen.len(), len, "visited once");
                assert!(expected.iter().all(|k| seen.binary_search(k).is_ok()));
            }
            let p = o;
            let best = all
                .iter()
                .map(|&bx| distance_squared(p, bx))
                .fold(f32::INFINITY, f32::min);
            for tree in [&whole, &joined] {
                let found = tree.nearest_point(p, f32::INFINITY, 1.0, |k| {
                    distance_squared(p, all[k as usize])
                });
                assert_eq!(found, best);
            }
        }
        // `meets_leaf` answers `true` for every ray that meets a box, and `false` for
        // every ray that misses all leaves' boxes grown by twice its padding.
        let leaf_boxes = |tree: &Bvh| -> Vec<(Vec3, Vec3)> {
            let grown = |w: &Wide, l: usize| {
                let b = |a: usize| w.bounds[a][l];
                let pad = Vec3::splat(2e-4);
                (
                    Vec3::new(b(0), b(1), b(2)) - pad,
                    Vec3::new(b(3), b(4), b(5)) + pad,
                )
            };
            let leaves = |w: &Wide| {
                (0..4)
                    .filter(|&l| w.count[l] > 0)
                    .map(|l| grown(w, l))
                    .collect::<Vec<_>>()
            };
            tree.wide.iter().flat_map(leaves).collect()
        };
        let (mut met, mut found_any) = (0, 0);
        for i in 0..2000 {
            let o = Vec3::new(rnd(), rnd(), rnd()) * 3.0 - 1.0;
            // Half the rays aimed at a box's corner, where rounding decides.
            let target = if i % 2 == 0 {
                all[i % all.len()].0
            } else {
                Vec3::new(rnd(), rnd(), rnd())
            };
            let d = (target - o).normalize();
            let any = all.iter().any(|&bx| meets(o, d, bx, f32::INFINITY));
            for tree in [&whole, &joined] {
                let found = tree.meets_leaf(o, d, 1e-4);
                assert!(!any || found, "a ray that meets a box is found");
                let near = leaf_boxes(tree)
                    .into_iter()
                    .any(|bx| meets(o, d, bx, f32::INFINITY));
                assert!(!found || near, "a ray found meets a leaf's grown box");
                found_any += found as usize;
            }
            met += any as usize;
        }
        assert!(met > 500 && met < 1900, "{met} of 2000 rays meet a box");
        assert!(found_any < 2 * 1990, "{found_any} of 4000 found");
        assert!(!Bvh::default().meets_leaf(Vec3::ZERO, Vec3::X, 1.0));
        // An axis-aligned ray in the plane of a box's face still meets it.
        let flat = Bvh::build(&[(Vec3::ZERO, Vec3::ONE)]);
        let mut hit = false;
        flat.each(Vec3::new(-1.0, 0.0, 0.5), Vec3::X, 9.0, |_| {
            hit = true;
            true
        });
        assert!(hit);
    }
}
