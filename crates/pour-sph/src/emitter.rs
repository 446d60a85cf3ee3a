//! Liquid sources: a block of particles at rest (the paper's set-up, §4 (2)) and a
//! pouring stream from a round nozzle.

use crate::math::{Real, Vec3};
use crate::neighbors::NeighborSearch;
use crate::particles::Particles;

/// Positions of a block of `count` particles on a cubic lattice of edge `spacing`,
/// centred on `center`: as near a cube as `count` allows, filled layer by layer from the
/// bottom.
pub fn block_positions(center: Vec3, count: usize, spacing: Real) -> Vec<Vec3> {
    if count == 0 {
        return Vec::new();
    }
    let n = (count as f64).cbrt().ceil() as usize;
    let layers = count.div_ceil(n * n);
    let extent = Vec3::new((n - 1) as Real, (n - 1) as Real, (layers - 1) as Real) * spacing;
    let origin = center - 0.5 * extent;
    (0..count)
        .map(|i| {
            let (x, y, z) = (i % n, (i / n) % n, i / (n * n));
            origin + Vec3::new(x as Real, y as Real, z as Real) * spacing
        })
        .collect()
}

/// A round nozzle that emits a jet: discs of particles on a hexagonal lattice, one disc
/// each time the jet has advanced by `layer_spacing`.
#[derive(Clone, Debug)]
pub struct StreamEmitter {
    position: Vec3,
    direction: Vec3,
    speed: Real,
    disc: Vec<Vec3>,
    layer_interval_s: f64,
    start_s: f64,
    total: usize,
    emitted: usize,
    next_layer_s: f64,
    min_distance: Real,
    blocked: u64,
}

/// What a stream emitter is asked to do.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StreamSpec {
    /// Centre of the nozzle (m).
    pub position_m: Vec3,
    /// Direction of the jet (unit vector).
    pub direction: Vec3,
    /// Speed of the jet (m/s), > 0.
    pub speed_m_s: Real,
    /// Radius of the jet (m).
    pub radius_m: Real,
    /// Particles per second; `None` for the jet's natural rate (a disc per rest spacing).
    pub rate_per_s: Option<Real>,
    /// When the nozzle opens (s).
    pub start_s: Real,
    /// How many particles it emits in all.
    pub count: usize,
}

impl StreamEmitter {
    /// An emitter for liquid particles at rest spacing `spacing` (m).
    pub fn new(spec: StreamSpec, spacing: Real) -> Self {
        let dir = spec.direction.normalize_or(-Vec3::Z);
        let disc = disc_offsets(dir, spec.radius_m, spacing);
        let natural_interval = (spacing / spec.speed_m_s) as f64;
        let layer_interval_s = match spec.rate_per_s {
            Some(rate) => (disc.len() as f64 / rate as f64).max(natural_interval),
            None => natural_interval,
        };
        Self {
            position: spec.position_m,
            direction: dir,
            speed: spec.speed_m_s,
            disc,
            layer_interval_s,
            start_s: spec.start_s as f64,
            total: spec.count,
            emitted: 0,
            next_layer_s: spec.start_s as f64,
            min_distance: 0.75 * spacing,
            blocked: 0,
        }
    }

    /// Where the particles of a disc are placed when it is emitted.
    pub fn disc_points(&self) -> impl Iterator<Item = Vec3> + '_ {
        self.disc.iter().map(|&o| self.position + o)
    }

    /// Particles of one disc.
    pub fn disc_len(&self) -> usize {
        self.disc.len()
    }

    /// The largest rate (particles/s) at which discs do not overlap.
    pub fn natural_rate(&self) -> f64 {
        self.disc.len() as f64 * self.speed as f64
            / (self.layer_interval_s * self.speed as f64).max(1e-12)
    }

    /// Particles emitted so far.
    pub fn emitted(&self) -> usize {
        self.emitted
    }

    /// What changes as it emits (emitted count, next layer's time, blocked slots), for
    /// checkpoints.
    pub(crate) fn progress(&self) -> (usize, f64, u64) {
        (self.emitted, self.next_layer_s, self.blocked)
    }

    /// Restores [`Self::progress`].
    pub(crate) fn set_progress(&mut self, (emitted, next_layer_s, blocked): (usize, f64, u64)) {
        self.emitted = emitted;
        self.next_layer_s = next_layer_s;
        self.blocked = blocked;
    }

    /// Whether every particle has been emitted.
    pub fn done(&self) -> bool {
        self.emitted >= self.total
    }

    /// Emission slots skipped because liquid was already there.
    pub fn blocked(&self) -> u64 {
        self.blocked
    }

    /// When the nozzle opens (s).
    pub fn start_s(&self) -> f64 {
        self.start_s
    }

    /// Emits the discs due by time `t` (s). A slot where liquid already is (closer than
    /// ¾ of the rest spacing) is skipped: the emitter never puts a particle on another.
    /// `search` must hold the current particles (its last update), which may have moved
    /// by less than a support radius since.
    pub fn emit(&mut self, t: f64, particles: &mut Particles, search: &NeighborSearch, rho0: Real) {
        while !self.done() && self.next_layer_s <= t {
            // Particles of a late disc are placed where the jet has carried them.
            let advance = self.direction * (self.speed * (t - self.next_layer_s) as Real);
            let v = self.direction * self.speed;
            let existing = particles.len();
            for &offset in &self.disc {
                if self.done() {
                    break;
                }
                let x = self.position + offset + advance;
                let min2 = self.min_distance * self.min_distance;
                let mut free = true;
                search.for_each_neighbor(x, &particles.position[..existing], |j, _, _| {
                    if j < existing && (particles.position[j] - x).length_squared() < min2 {
                        free = false;
                    }
                });
                if free {
                    particles.push(x, v, rho0);
                    self.emitted += 1;
                } else {
                    self.blocked += 1;
                }
            }
            self.next_layer_s += self.layer_interval_s;
        }
    }
}

/// Offsets of a hexagonal lattice of edge `spacing` within radius `radius` in the plane
/// normal to `dir`; at least the centre.
fn disc_offsets(dir: Vec3, radius: Real, spacing: Real) -> Vec<Vec3> {
    let (u, w) = dir.any_orthonormal_pair();
    let mut out = Vec::new();
    let rows = (radius / (spacing * 0.866)).floor() as i32;
    for row in -rows..=rows {
        let y = row as Real * spacing * 0.866;
        let shift = if row.rem_euclid(2) == 1 {
            0.5 * spacing
        } else {
            0.0
        };
        let cols = ((radius + spacing) / spacing).ceil() as i32;
        for col in -cols..=cols {
            let x = col as Real * spacing + shift;
            if x * x + y * y <= radius * radius + 1e-9 {
                out.push(u * x + w * y);
            }
        }
    }
    if out.is_empty() {
        out.push(Vec3::ZERO);
    }
    out
}

/// Up to `count` points of a cubic lattice of spacing `spacing` (m) in the cavity of
/// `solids[target]` at its pose at time 0, lowest first: the lattice is the solid's own
/// (upright), its first layer half a spacing above the cavity's bottom, and a point is
/// taken where the solid holds liquid at least half a spacing from the material of every
/// solid at time 0 (so that the liquid's volume ends at the walls, and goes round a
/// spoon standing in the cup or another container's wall through the cavity). Fewer
/// points come back if the cavity has room for fewer.
pub fn fill_positions(
    solids: &[crate::solid::Solid],
    target: usize,
    count: usize,
    spacing: Real,
) -> Vec<Vec3> {
    let solid = &solids[target];
    let Some(b) = solid.shape.local_bounds() else {
        return Vec::new();
    };
    let others: Vec<(&crate::solid::Solid, crate::solid::SolidState)> = solids
        .iter()
        .enumerate()
        .filter(|&(k, _)| k != target)
        .map(|(_, o)| (o, o.state_at(0.0)))
        .collect();
    let clear_of_others = |x: Vec3| {
        others.iter().all(|(o, st)| {
            st.bound.beyond(x, 0.499 * spacing)
                || o.shape.material_sdf(st.pose.to_local(x)) >= 0.499 * spacing
        })
    };
    let s = spacing;
    let bottom = solid.inner_bottom_z();
    let top = solid.rim_z();
    let cells = |lo: Real, hi: Real| ((lo / s).floor() as i64, (hi / s).ceil() as i64);
    let (x0, x1) = cells(b.min.x, b.max.x);
    let (y0, y1) = cells(b.min.y, b.max.y);
    let layers = (((top - bottom) / s).floor().max(0.0) as usize).min(1 << 20);
    let pose = solid.state_at(0.0).pose;
    let mut out = Vec::new();
    'layers: for k in 0..layers {
        let z = bottom + (k as Real + 0.5) * s;
        for j in y0..y1 {
            for i in x0..x1 {
                let p = Vec3::new((i as Real + 0.5) * s, (j as Real + 0.5) * s, z);
                if solid.shape.holds(p) && solid.shape.material_sdf(p) >= 0.499 * s {
                    let x = pose.to_world(p);
                    if !clear_of_others(x) {
                        continue;
                    }
                    if out.len() == count {
                        break 'layers;
                    }
                    out.push(x);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbors::NeighborMethod;

    #[test]
    fn block_has_count_particles_at_spacing() {
        let b = block_positions(Vec3::new(0.0, 0.0, 1.0), 2000, 0.027);
        assert_eq!(b.len(), 2000);
        let min = b
            .iter()
            .enumerate()
            .flat_map(|(i, a)| b[i + 1..].iter().map(move |c| a.distance(*c)))
            .fold(f32::INFINITY, f32::min);
        assert!((min - 0.027).abs() < 1e-5);
    }

    #[test]
    fn stream_never_places_particles_on_others() {
        let spacing = 0.027;
        let spec = StreamSpec {
            position_m: Vec3::new(0.0, 0.0, 0.5),
            direction: -Vec3::Z,
            speed_m_s: 1.0,
            radius_m: 0.05,
            rate_per_s: None,
            start_s: 0.0,
            count: 500,
        };
        let mut e = StreamEmitter::new(spec, spacing);
        assert!(e.disc_len() >= 7);
        let mut p = Particles::new(0.02);
        let mut search = NeighborSearch::new(NeighborMethod::Exact, 0.0457);
        // Nothing moves here (no simulation): the second disc, due at 0.027 s and
        // carried 0.013 m by the jet at 0.04 s, would overlap the first and is refused.
        search.update(&p.position);
        e.emit(0.0, &mut p, &search, 1000.0);
        assert_eq!(p.len(), e.disc_len());
        search.update(&p.position);
        e.emit(0.04, &mut p, &search, 1000.0);
        assert_eq!(p.len(), e.disc_len());
        assert_eq!(e.blocked(), e.disc_len() as u64);
        // Once the first disc has moved away, the next one is emitted.
        for x in &mut p.position {
            x.z -= 0.1;
        }
        search.update(&p.position);
        e.emit(0.06, &mut p, &search, 1000.0);
        assert_eq!(p.len(), 2 * e.disc_len());
        for (i, a) in p.position.iter().enumerate() {
            for b in &p.position[i + 1..] {
                assert!(a.distance(*b) >= 0.75 * spacing - 1e-6);
            }
        }
    }
}
