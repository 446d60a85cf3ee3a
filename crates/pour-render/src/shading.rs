//! Light transport: the liquid's look, the studio environment, and the tracer that
//! follows one camera ray through glass solids, liquid, particles, opaque solids and
//! the floor.
//!
//! Models: Fresnel reflectance by Schlick (1994); absorption in the liquid and in the
//! glass by Beer–Lambert, with a constant in-scattered colour so that deep liquid keeps
//! its body colour instead of turning black; Snell refraction at the liquid surface;
//! specular highlights by Blinn–Phong (Blinn 1977). Glass walls are thin, so rays pass
//! them unbent (their refraction would shift the picture by about the wall thickness).
//! Opaque solids are diffuse (Lambert) under the key light and the sky.

use crate::accel::{MeshAccel, MeshHit, SphereAccel, SphereHit, WALL_TOUCH_M};
use crate::contact::{self, Contact};
use crate::solid_accel::{LineCrossings, Material, SolidAccel, SolidHit};
use glam::Vec3;

/// How a liquid looks: its absorption, its body colour and its refractive index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiquidLook {
    /// Fraction of red, green and blue light (linear) that passes through
    /// `reference_depth_m` of liquid (Beer–Lambert: `T(d) = T_ref^(d / d_ref)`).
    pub transmittance_rgb: [f32; 3],
    /// The depth at which `transmittance_rgb` holds (m).
    pub reference_depth_m: f32,
    /// Linear colour of the light the liquid scatters towards the eye where it is
    /// deep (its body colour under the studio light).
    pub body_rgb: [f32; 3],
    /// Refractive index (water 1.33).
    pub refractive_index: f32,
}

/// sRGB byte to linear intensity.
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear intensity to an sRGB byte.
pub fn linear_to_srgb(c: f32) -> u8 {
    static TABLE: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..SRGB_TABLE_SIZE)
            .map(|i| linear_to_srgb_exact(i as f32 / (SRGB_TABLE_SIZE - 1) as f32))
            .collect()
    });
    let c = if c.is_finite() {
        c.clamp(0.0, 1.0)
    } else {
        0.0
    };
    table[(c * (SRGB_TABLE_SIZE - 1) as f32 + 0.5) as usize]
}

/// Entries of the linear-to-sRGB table: fine enough that every byte is reached.
const SRGB_TABLE_SIZE: usize = 1 << 14;

fn linear_to_srgb_exact(c: f32) -> u8 {
    let c = if c.is_finite() {
        c.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

impl LiquidLook {
    /// Red wine: deep, nearly opaque through the bulk of a glass, ruby where thin.
    pub fn red_wine() -> LiquidLook {
        LiquidLook {
            transmittance_rgb: [0.5, 0.012, 0.03],
            reference_depth_m: 0.05,
            body_rgb: [0.11, 0.003, 0.008],
            refractive_index: 1.34,
        }
    }

    /// Water: pale and clear, faintly blue-green through large depths.
    pub fn water() -> LiquidLook {
        LiquidLook {
            transmittance_rgb: [0.80, 0.93, 0.96],
            reference_depth_m: 0.5,
            body_rgb: [0.03, 0.05, 0.06],
            refractive_index: 1.33,
        }
    }

    /// A liquid of sRGB colour `rgb`: that colour is what light keeps after 0.1 m of
    /// it, and a darker shade of it is its body colour.
    pub fn from_rgb(rgb: [u8; 3]) -> LiquidLook {
        let lin = rgb.map(srgb_to_linear);
        LiquidLook {
            transmittance_rgb: lin,
            reference_depth_m: 0.1,
            body_rgb: lin.map(|c| 0.2 * c),
            refractive_index: 1.33,
        }
    }

    /// Absorption coefficient per channel (1/m).
    pub fn absorption_per_m(&self) -> Vec3 {
        let d = if self.reference_depth_m.is_finite() && self.reference_depth_m > 0.0 {
            self.reference_depth_m
        } else {
            0.1
        };
        Vec3::from(self.transmittance_rgb.map(|t| {
            let t = if t.is_finite() {
                t.clamp(1e-4, 1.0)
            } else {
                0.5
            };
            -t.ln() / d
        }))
    }

    fn ior(&self) -> f32 {
        if self.refractive_index.is_finite() {
            self.refractive_index.clamp(1.0, 3.0)
        } else {
            1.33
        }
    }

    fn body(&self) -> Vec3 {
        Vec3::from(self.body_rgb.map(|c| {
            if c.is_finite() {
                c.clamp(0.0, 1.0)
            } else {
                0.0
            }
        }))
    }
}

/// Schlick's (1994) approximation of Fresnel reflectance at incidence cosine `cos`
/// between media of refractive index ratio `ior`.
pub fn schlick(cos: f32, ior: f32) -> f32 {
    let r0 = ((ior - 1.0) / (ior + 1.0)).powi(2);
    let m = (1.0 - cos.clamp(0.0, 1.0)).powi(5);
    r0 + (1.0 - r0) * m
}

/// Mirror direction of `d` about unit `n`.
fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// Snell refraction of unit `d` through unit `n` (facing against `d`) with index ratio
/// `eta = n_from / n_to`; `None` on total internal reflection.
fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    (k >= 0.0).then(|| (eta * d + (eta * cos_i - k.sqrt()) * n).normalize())
}

fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Glass: refractive index and absorption (1/m) — slightly green, as soda-lime glass
/// is, which darkens the walls where the eye looks along them (the silhouette).
const GLASS_IOR: f32 = 1.5;
const GLASS_ABSORPTION_PER_M: Vec3 = Vec3::new(2.2, 1.5, 1.8);
/// The sky's colour at the horizon, into which the floor fades far away.
const HORIZON: Vec3 = Vec3::new(0.62, 0.63, 0.66);
/// Offset of a ray's new origin past the surface it left (m).
const EPS_M: f32 = 1e-4;

/// How far off a wall (m, along its normal) a liquid surface that stands `standoff_m`
/// off it still counts as lying on it: the stand-off and the tracer's step off a surface
/// on either side. Both the way into the liquid through the glass and the way out
/// through a facet on a wall test against it.
fn wall_reach(standoff_m: f32) -> f32 {
    standoff_m + 2.0 * EPS_M
}
/// Most surfaces one camera ray passes (glass, liquid) before it is cut off.
const MAX_EVENTS: usize = 14;
/// Fraction of the key light that one pass through glass lets through besides its
/// absorption: both surfaces' reflections at the light's typical incidence.
const GLASS_PASS: f32 = 0.84;
/// Most glass crossings a shadow ray counts: enough for the two walls of four vessels.
const MAX_SHADOW_CROSSINGS: usize = 16;

/// Where a ray is inside a glass solid: from `t0` to `t1` (m along a unit direction),
/// with the solid's outward unit normals at both ends; `t0 = 0` when the ray starts
/// inside.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Span {
    t0: f32,
    n0: Vec3,
    t1: f32,
    n1: Vec3,
}

/// The studio: a sky gradient with a large soft box (the key light) and a vertical
/// strip light, both of which the glass and the liquid reflect.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Environment {
    /// Unit direction towards the key light.
    pub light_dir: Vec3,
    /// Unit horizontal directions towards the strip lights and the back soft box.
    strip_dir: Vec3,
    fill_dir: Vec3,
    back_dir: Vec3,
    box_dir: Vec3,
    floor_z: f32,
    /// The shadow rays' directions, `light_dir` offset by each of `LIGHT_JITTER`.
    shadow_dirs: [Vec3; LIGHT_JITTER.len()],
}

impl Environment {
    /// The studio lit from the camera's upper left, slightly from behind the subject,
    /// with the strip light on the camera's right.
    pub(crate) fn new(camera_forward: Vec3, floor_z: f32) -> Environment {
        let f = Vec3::new(camera_forward.x, camera_forward.y, 0.0).normalize_or(Vec3::Y);
        let left = Vec3::Z.cross(f);
        let light_dir = (0.35 * f + 0.75 * left + 1.25 * Vec3::Z).normalize();
        let strip_dir = (-0.9 * f - 0.9 * left).normalize();
        let fill_dir = (-0.7 * f + 1.0 * left).normalize();
        let box_dir = (f - 0.2 * left).normalize();
        let u = light_dir.cross(Vec3::Z).normalize_or(Vec3::X);
        let v = u.cross(light_dir);
        let shadow_dirs = LIGHT_JITTER.map(|(jx, jy)| (light_dir + jx * u + jy * v).normalize());
        Environment {
            shadow_dirs,
            light_dir,
            strip_dir,
            fill_dir,
            back_dir: f,
            box_dir,
            floor_z,
        }
    }

    /// The shadow rays' directions, one per sample of a pixel.
    pub(crate) fn shadow_dirs(&self) -> &[Vec3] {
        &self.shadow_dirs
    }

    /// The floor's height (m).
    pub(crate) fn floor_z(&self) -> f32 {
        self.floor_z
    }

    /// Radiance (linear) seen along unit direction `d` with nothing in the way.
    pub(crate) fn sky(&self, d: Vec3) -> Vec3 {
        let horizon = HORIZON;
        let zenith = Vec3::new(0.12, 0.16, 0.25);
        let mut c = if d.z < 0.0 {
            // Below the horizon a reflected ray sees the floor, far and unshadowed.
            let ground = Vec3::new(0.30, 0.29, 0.28);
            ground.lerp(horizon, smoothstep(-0.25, 0.0, d.z))
        } else {
            horizon.lerp(zenith, d.z.powf(0.4))
        };
        c += Vec3::splat(24.0) * smoothstep(0.975, 0.99, d.dot(self.light_dir));
        // Tall strip lights beside the camera, which walls reflect as vertical streaks,
        // and a wide soft box behind the subject, which the rim and the liquid's free
        // surface reflect.
        let h = Vec3::new(d.x, d.y, 0.0).normalize_or_zero();
        for (dir, strength, half_width) in
            [(self.strip_dir, 10.0, 0.07), (self.fill_dir, 4.0, 0.05)]
        {
            let across = h.dot(Vec3::Z.cross(dir)).abs();
            if h.dot(dir) > 0.0 {
                c += Vec3::splat(strength)
                    * (1.0 - smoothstep(half_width, half_width + 0.04, across))
                    * smoothstep(-0.6, -0.45, d.z)
                    * (1.0 - smoothstep(0.5, 0.65, d.z));
            }
        }
        let band = smoothstep(0.16, 0.24, d.z) * (1.0 - smoothstep(0.45, 0.55, d.z));
        c += Vec3::splat(0.5) * smoothstep(0.88, 0.95, h.dot(self.back_dir)) * band;
        c += Vec3::splat(3.0) * smoothstep(0.990, 0.996, h.dot(self.box_dir)) * band;
        c
    }

    /// Blinn–Phong highlight of the key light on a surface of normal `n` seen along `d`.
    fn highlight(&self, n: Vec3, d: Vec3, exponent: f32, strength: f32) -> Vec3 {
        let h = (self.light_dir - d).normalize_or_zero();
        Vec3::splat(strength * n.dot(h).max(0.0).powf(exponent))
    }
}

/// The liquid's surface ready for ray queries, with its look's constants worked out
/// once per frame.
pub(crate) struct Liquid<'a> {
    pub mesh: MeshAccel<'a>,
    absorption: Vec3,
    body: Vec3,
    ior: f32,
}

impl<'a> Liquid<'a> {
    pub(crate) fn new(mesh: MeshAccel<'a>, look: &LiquidLook) -> Liquid<'a> {
        Liquid {
            mesh,
            absorption: look.absorption_per_m(),
            body: look.body(),
            ior: look.ior(),
        }
    }
}

/// What a frame holds: optionally solids, a liquid and particles, and the studio.
pub(crate) struct Scene<'a> {
    pub solids: Option<&'a SolidAccel>,
    /// The floor's distances to the solids (`None` if none comes near it).
    pub contact: Option<&'a Contact>,
    pub liquid: Option<Liquid<'a>>,
    pub spheres: Option<SphereAccel>,
    pub env: Environment,
}

/// The kind of surface a ray met, for anti-aliasing edge detection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Event {
    Sky = 1,
    Floor = 2,
    Glass = 3,
    Liquid = 4,
    Sphere = 5,
    Opaque = 6,
}

/// Offsets of the light direction for the shadow ray of each sample: the key light is
/// a disc, so samples see slightly different shadows, which softens their edges.
const LIGHT_JITTER: [(f32, f32); 5] = [
    (0.0, 0.0),
    (0.04, 0.015),
    (-0.015, 0.04),
    (-0.04, -0.015),
    (0.015, -0.04),
];

impl Scene<'_> {
    /// The radiance (linear) along the ray from `o` in unit direction `d`, a code of
    /// the first surfaces it met, and whether it met an opaque solid (whose shadow ray
    /// leaves the ray's line). `sample` selects the shadow ray's light offset.
    pub(crate) fn radiance(&self, mut o: Vec3, mut d: Vec3, sample: usize) -> (Vec3, u32, bool) {
        let mut acc = Vec3::ZERO;
        let mut throughput = Vec3::ONE;
        let mut in_liquid = false;
        let mut code = 0u32;
        let mut opaque = false;
        // The liquid's and the particles' nearest hits along the current line, kept
        // across glass passes, which do not bend rays: the solids' query is then
        // bounded by them. `ahead` is how far the origin has moved since.
        let mut line: Option<(Option<MeshHit>, Option<SphereHit>)> = None;
        let mut ahead = 0.0f32;
        // The solids' hits along the same line, up to the liquid or the particles (or
        // the floor), found with it: the glass passes along it read them instead of
        // querying again from each exit.
        let mut solid_line = LineCrossings::EMPTY;
        // Whether the ray has just left the liquid through its surface on a glass wall,
        // so that it enters the glass as from the liquid, with no air between.
        let mut on_glass = false;
        for event_index in 0..MAX_EVENTS {
            let from_liquid = std::mem::take(&mut on_glass) || in_liquid;
            let floor_t = if d.z < -1e-6 {
                (self.env.floor_z - o.z) / d.z
            } else {
                f32::INFINITY
            };
            let floor_t = if floor_t > EPS_M {
                floor_t
            } else {
                f32::INFINITY
            };
            // The exit may lie just past the floor where a solid stands on it.
            let floor_reach = floor_t + 1e-4 * (1.0 + floor_t);
            let ahead_of = |t: f32| t - ahead > EPS_M;
            let kept = line.filter(|(m, s)| {
                m.is_none_or(|h| ahead_of(h.t)) && s.is_none_or(|h| ahead_of(h.t))
            });
            let (mesh_hit, sphere_hit) = match kept {
                Some((m, s)) => (
                    m.map(|h| MeshHit {
                        t: h.t - ahead,
                        ..h
                    }),
                    s.map(|h| SphereHit {
                        t: h.t - ahead,
                        ..h
                    }),
                ),
                None => {
                    let m = self
                        .liquid
                        .as_ref()
                        .and_then(|l| l.mesh.intersect(o, d, EPS_M, floor_t));
                    let s = self
                        .spheres
                        .as_ref()
                        .and_then(|s| s.intersect(o, d, EPS_M, m.map_or(floor_t, |h| h.t)));
                    (line, ahead) = (Some((m, s)), 0.0);
                    if let Some(solids) = self.solids {
                        let other_t = s.map(|h| h.t).or(m.map(|h| h.t));
                        solid_line =
                            solids.line_crossings(o, d, EPS_M, other_t.unwrap_or(floor_reach));
                    }
                    (m, s)
                }
            };
            let other_t = sphere_hit.map(|h| h.t).or(mesh_hit.map(|h| h.t));
            let pair = self.solids.as_ref().and_then(|s| {
                let bound = other_t.unwrap_or(floor_reach);
                let (h, exit) = solid_line
                    .pair(s, d, ahead, EPS_M, bound, EPS_M)
                    .unwrap_or_else(|| s.intersect_pair(o, d, EPS_M, bound, EPS_M))
                    .filter(|(h, _)| h.t < floor_t)?;
                // Glass entered before the liquid or a particle but left after it (where
                // one pokes into a wall): its exit lies beyond that search. Only the
                // nearest hit is wanted, which a query that stops there finds cheaply.
                let exit = match exit {
                    None if h.entering && h.material == Material::Glass && other_t.is_some() => {
                        s.intersect(o, d, h.t + EPS_M, floor_reach)
                    }
                    exit => exit,
                };
                Some((h, exit))
            });
            let solid_hit = pair.map(|(h, _)| h);
            // A ray that leaves glass first started inside it: its pass starts here.
            let solid_t = solid_hit.map_or(f32::INFINITY, |h| {
                if h.entering || h.material != Material::Glass {
                    h.t
                } else {
                    0.0
                }
            });
            // The solids were searched nearer than the particles and the liquid, the
            // particles nearer than the liquid: the first hit found wins.
            let event = if let Some(h) = solid_hit {
                match h.material {
                    Material::Glass => Event::Glass,
                    Material::Opaque(_) => Event::Opaque,
                }
            } else if sphere_hit.is_some() {
                Event::Sphere
            } else if mesh_hit.is_some() {
                Event::Liquid
            } else if floor_t.is_finite() {
                Event::Floor
            } else {
                Event::Sky
            };
            if event_index < 3 {
                code = code * 8 + event as u32;
            }
            let distance = match event {
                Event::Sphere => sphere_hit.map_or(0.0, |h| h.t),
                Event::Liquid => mesh_hit.map_or(0.0, |h| h.t),
                Event::Glass | Event::Opaque => solid_t,
                Event::Floor => floor_t,
                Event::Sky => 2.0,
            };
            if in_liquid && let Some(liquid) = &self.liquid {
                let t = (-liquid.absorption * distance.min(2.0)).exp();
                acc += throughput * (Vec3::ONE - t) * liquid.body;
                throughput *= t;
            }
            match event {
                Event::Sky => {
                    acc += throughput * self.env.sky(d);
                    break;
                }
                Event::Floor => {
                    let p = o + d * floor_t;
                    acc += throughput * self.floor(p, floor_t, sample);
                    break;
                }
                Event::Sphere => {
                    let h = sphere_hit.expect("sphere event has a hit");
                    let n = h.normal;
                    let diffuse = 0.35 + 0.75 * n.dot(self.env.light_dir).max(0.0);
                    acc += throughput * (h.colour * diffuse + self.env.highlight(n, d, 60.0, 0.35));
                    break;
                }
                Event::Opaque => {
                    let h = solid_hit.expect("opaque event has a hit");
                    opaque = true;
                    let Material::Opaque(albedo) = h.material else {
                        break;
                    };
                    let n = if h.normal.dot(d) > 0.0 {
                        -h.normal
                    } else {
                        h.normal
                    };
                    acc += throughput * self.opaque(o + d * h.t, n, d, albedo, sample);
                    break;
                }
                Event::Glass => {
                    let (h, exit) = pair.expect("glass event has a hit");
                    let s = glass_span(h, exit);
                    let (through, next) =
                        self.pass_glass(s, o, d, !from_liquid, &mut acc, throughput);
                    throughput *= through;
                    // Liquid against a wall is meshed onto the wall's surface: its
                    // vertices within rounding on either side of it, its flat facets
                    // between them standing off a curved wall by up to their sagitta.
                    // A liquid surface crossed inside the glass, or so close behind it
                    // that the next query would not see it, or on a facet that lies on
                    // the wall and no farther off it (along its normal) than the facet
                    // stands off, is crossed where the ray leaves the glass, glass to
                    // liquid (or liquid to glass) with no air between. Passed over, the
                    // ray would take the liquid's far side for its near one; taken as a
                    // separate surface, it would add a reflection of the sky where
                    // facets stand off the wall and none where vertices touch it: dots.
                    let crossed = line.and_then(|(m, _)| m).filter(|m| {
                        let t = m.t - ahead;
                        // Along the ray at most sixteen times as far, so that a grazing
                        // ray does not reach a surface far past the wall: leaving a wall
                        // of radius R, a ray stays within g of it for up to √(2Rg),
                        // 13 mm for R = 0.1 m and g = 0.84 mm (edges are jagged at 4×).
                        let on_wall = m.wall_standoff_m.is_some_and(|gap| {
                            t - s.t1 <= 16.0 * wall_reach(gap)
                                && (t - s.t1) * d.dot(s.n1).abs() <= wall_reach(gap)
                        });
                        t > EPS_M && m.entering != in_liquid && (t <= s.t1 + 2.0 * EPS_M || on_wall)
                    });
                    let Some((m, liquid)) = crossed.zip(self.liquid.as_ref()) else {
                        ahead += (next - o).dot(d);
                        o = next;
                        if throughput.max_element() < 2e-3 {
                            break;
                        }
                        continue;
                    };
                    // The thin glass does not bend the ray, so it bends as from air (or
                    // into it), and reflects totally where liquid into air would. The
                    // liquid there lies on the wall, so the wall's smooth normal is its
                    // surface's: the mesh's facets along the wall would speckle it.
                    let against_glass = MeshHit { normal: s.n1, ..m };
                    let (n, eta) = liquid_interface(&against_glass, d, liquid.ior);
                    match refract(d, n, eta) {
                        Some(t) => {
                            // On from past both the glass and the liquid's surface, so
                            // that the next query does not meet that surface again.
                            o += d * (m.t - ahead).max(s.t1 + EPS_M);
                            d = t;
                            in_liquid = m.entering;
                        }
                        None => {
                            // Back into the liquid from where it meets the glass.
                            o += d * (m.t - ahead);
                            d = reflect(d, n);
                        }
                    }
                    o += d * EPS_M;
                    line = None;
                }
                Event::Liquid => {
                    let Some(liquid) = &self.liquid else { break };
                    let h = mesh_hit.expect("liquid event has a hit");
                    let p = o + d * h.t;
                    // Leaving the liquid through a facet that lies on a wall, with the
                    // glass right behind it (no farther off than the facet stands off
                    // the wall): the liquid's surface is the wall's, so it bends about
                    // the wall's smooth normal and enters the glass with no air between,
                    // as where the ray enters the liquid (the glass event). Else the
                    // glass would reflect the sky where facets stand off the wall and
                    // not where they lie in it: dots.
                    // The query starts as far back as a facet's corners may lie inside
                    // the glass, so that it meets the glass's entry there too.
                    let glass = h
                        .wall_standoff_m
                        .filter(|_| !h.entering)
                        .zip(self.solids)
                        .and_then(|(gap, solids)| {
                            let reach = wall_reach(gap);
                            let back = 4.0 * wall_reach(WALL_TOUCH_M);
                            let from = p - d * back;
                            solids
                                .intersect(from, d, 0.0, back + 4.0 * reach)
                                .filter(|g| {
                                    g.entering
                                        && g.material == Material::Glass
                                        && (g.t - back) * d.dot(g.normal).abs() <= reach
                                })
                        });
                    on_glass = glass.is_some();
                    let h = glass.map_or(h, |g| MeshHit {
                        normal: g.normal,
                        ..h
                    });
                    let (n, eta) = liquid_interface(&h, d, liquid.ior);
                    // Onto the glass the liquid meets no air: the pass through the glass
                    // counts what its entry reflects, as where the ray comes the other
                    // way (the glass event).
                    let f = if on_glass {
                        0.0
                    } else {
                        schlick(-d.dot(n), liquid.ior)
                    };
                    if h.entering {
                        let r = reflect(d, n);
                        acc += throughput
                            * f
                            * (self.env.sky(r) + self.env.highlight(n, d, 180.0, 4.0));
                    }
                    match refract(d, n, eta) {
                        Some(t) => {
                            throughput *= 1.0 - f;
                            d = t;
                            in_liquid = h.entering;
                        }
                        None => d = reflect(d, n),
                    }
                    o = p + d * EPS_M;
                    line = None;
                }
            }
            if throughput.max_element() < 2e-3 {
                break;
            }
        }
        (acc, code, opaque)
    }

    /// An opaque surface at `p` of unit normal `n` (facing the ray `d`) and linear
    /// albedo `albedo`: the sky's light (less on faces turned down), the key light
    /// through whatever stands in its way, and a faint highlight.
    fn opaque(&self, p: Vec3, n: Vec3, d: Vec3, albedo: Vec3, sample: usize) -> Vec3 {
        let l = self.env.shadow_dirs[sample % LIGHT_JITTER.len()];
        let lit = n.dot(l).max(0.0);
        let shadow = if lit > 0.0 {
            self.shadow(p + n * EPS_M, l)
        } else {
            Vec3::ZERO
        };
        let ambient = 0.42 * (0.6 + 0.4 * n.z);
        albedo * (ambient + 0.95 * lit * shadow) + self.env.highlight(n, d, 40.0, 0.12) * shadow
    }

    /// One pass through a glass wall: adds the reflection at the entry (if the ray
    /// comes from air) to `acc`, and returns the fraction transmitted and where the ray
    /// continues.
    fn pass_glass(
        &self,
        s: Span,
        o: Vec3,
        d: Vec3,
        from_air: bool,
        acc: &mut Vec3,
        throughput: Vec3,
    ) -> (Vec3, Vec3) {
        let t0 = s.t0.max(0.0);
        let cos0 = (-d.dot(s.n0)).abs();
        let cos1 = d.dot(s.n1).abs();
        let ior_in = if from_air {
            GLASS_IOR
        } else {
            GLASS_IOR / 1.33
        };
        let f0 = if s.t0 > 0.0 {
            schlick(cos0, ior_in)
        } else {
            0.0
        };
        let f1 = schlick(cos1, GLASS_IOR);
        if s.t0 > 0.0 && from_air {
            let n = if s.n0.dot(d) < 0.0 { s.n0 } else { -s.n0 };
            let r = reflect(d, n);
            *acc += throughput
                * (f0 * self.env.sky(r) + self.env.highlight(n, d, 400.0, 2.5 * f0 / 0.04));
        }
        let length = (s.t1 - t0).max(0.0);
        let through = (1.0 - f0) * (1.0 - f1) * (-GLASS_ABSORPTION_PER_M * length).exp();
        (through, o + d * (s.t1 + EPS_M))
    }

    /// The floor at `p` seen from `distance` away: lit by the key light
    /// through whatever stands in its way, darkened where it touches a solid, and
    /// fading into the horizon far away.
    fn floor(&self, p: Vec3, distance: f32, sample: usize) -> Vec3 {
        let tile = 0.2;
        let checker =
            ((p.x / tile).floor() as i64 + (p.y / tile).floor() as i64).rem_euclid(2) as f32;
        let albedo = Vec3::new(0.40, 0.39, 0.37) * (0.95 + 0.05 * checker);
        let l = self.env.light_dir;
        let shadow = self.shadow(p, self.env.shadow_dirs[sample % LIGHT_JITTER.len()]);
        // Contact darkening: ambient light is blocked close to the solids.
        let gap = match (&self.solids, &self.contact) {
            (Some(s), Some(c)) => c.gap(s, p),
            _ => contact::RANGE_M,
        };
        let ao = (1.0 - 0.6 * darkening(gap, 0.025)) * (1.0 - 0.25 * darkening(gap, 0.12));
        let lit = albedo * (0.42 * ao + 0.95 * l.z.max(0.0) * shadow);
        let fog = 1.0 - (-distance / 9.0).exp();
        lit.lerp(HORIZON, fog)
    }

    /// The fraction (per channel) of key light that reaches `p` along `l`: glass
    /// passes most of it, liquid absorbs by its depth along the way (Beer–Lambert),
    /// opaque solids none.
    fn shadow(&self, p: Vec3, l: Vec3) -> Vec3 {
        let mut t = Vec3::ONE;
        if let Some(s) = &self.solids {
            let mut hits = [(0.0f32, false); MAX_SHADOW_CROSSINGS];
            let Some(n) = s.crossings(p, l, EPS_M, f32::INFINITY, &mut hits) else {
                return Vec3::ZERO;
            };
            // Each exit closes a pass from the entry before it (from `p` if none); an
            // entry without its exit is a pass without thickness.
            let mut entry: Option<f32> = None;
            for &(th, entering) in &hits[..n] {
                if entering {
                    if entry.replace(th).is_some() {
                        t *= GLASS_PASS;
                    }
                } else {
                    let length = th - entry.take().unwrap_or(0.0);
                    t *= GLASS_PASS * (-GLASS_ABSORPTION_PER_M * length).exp();
                }
            }
            if entry.is_some() {
                t *= GLASS_PASS;
            }
        }
        if let Some(liquid) = &self.liquid {
            // The depth of liquid along the ray: the lengths from each exit back to the
            // crossing before it, up to 8 crossings at least `EPS_M` apart and each
            // within 10 m of the one before, all found in one traversal.
            let mut hits = [(0.0f32, false); 16];
            let n = liquid
                .mesh
                .crossings(p, l, EPS_M, 8.0 * (10.0 + EPS_M), &mut hits);
            let (mut depth, mut last, mut taken) = (0.0, 0.0, 0);
            for &(th, entering) in &hits[..n] {
                if taken == 8 || th - last >= 10.0 {
                    break;
                }
                if th - last <= EPS_M {
                    continue;
                }
                if !entering {
                    depth += th - last;
                }
                last = th + EPS_M;
                taken += 1;
            }
            if depth > 0.0 {
                t *= (-liquid.absorption * depth.min(2.0)).exp() * 0.9;
            }
        }
        if let Some(s) = &self.spheres
            && s.intersect(p, l, EPS_M, 10.0).is_some()
        {
            t *= 0.25;
        }
        t
    }
}

/// At the liquid's surface `h` met along `d`: the surface's unit normal facing the ray,
/// and the ratio of refractive indices across it (into the liquid, or out of it), for
/// a liquid of index `ior`.
fn liquid_interface(h: &MeshHit, d: Vec3, ior: f32) -> (Vec3, f32) {
    let n = if h.entering { h.normal } else { -h.normal };
    let n = if n.dot(d) > 0.0 { -n } else { n };
    (n, if h.entering { 1.0 / ior } else { ior })
}

/// The pass through glass that starts with hit `h` (its entry, or its exit for a ray
/// that started inside): to `next` if that is its exit, else none (a sheet without
/// thickness), as where a mesh is not closed.
fn glass_span(h: SolidHit, next: Option<SolidHit>) -> Span {
    if !h.entering {
        return Span {
            t0: 0.0,
            n0: h.normal,
            t1: h.t,
            n1: h.normal,
        };
    }
    let exit = next.filter(|e| !e.entering && e.material == Material::Glass);
    let (t1, n1) = exit.map_or((h.t, h.normal), |e| (e.t, e.normal));
    Span {
        t0: h.t,
        n0: h.normal,
        t1,
        n1,
    }
}

/// How much a solid `gap` metres away darkens the floor, for a falloff length `scale`:
/// `exp(−gap/scale)`, shifted and rescaled to be 1 at contact and 0 at
/// [`contact::RANGE_M`], so that nothing farther needs a search.
fn darkening(gap: f32, scale: f32) -> f32 {
    let tail = (-contact::RANGE_M / scale).exp();
    (((-gap / scale).exp() - tail) / (1.0 - tail)).max(0.0)
}

/// Tone mapping: Narkowicz's (2015) fit of the ACES filmic curve, so that highlights
/// roll off instead of clipping; returns display-linear values in `[0, 1]`.
pub(crate) fn tonemap(c: Vec3) -> Vec3 {
    let x = c.max(Vec3::ZERO) * 0.8;
    let x = if x.is_finite() { x } else { Vec3::ZERO };
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(Vec3::ZERO, Vec3::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schlick_limits() {
        assert!((schlick(1.0, 1.5) - 0.04).abs() < 1e-6);
        assert!((schlick(0.0, 1.5) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn refraction_obeys_snell() {
        let n = Vec3::Z;
        let d = Vec3::new(0.6, 0.0, -0.8);
        let t = refract(d, n, 1.0 / 1.33).unwrap();
        assert!((t.x - 0.6 / 1.33).abs() < 1e-5);
        assert!(refract(Vec3::new(0.9, 0.0, -0.435_889_9), n, 1.5).is_none());
    }

    #[test]
    fn srgb_round_trip_and_presets() {
        for b in [0u8, 1, 50, 128, 200, 255] {
            assert_eq!(linear_to_srgb(srgb_to_linear(b)), b);
        }
        let wine = LiquidLook::red_wine().absorption_per_m();
        assert!(wine.x < wine.y && wine.x < wine.z, "wine lets red through");
        let water = LiquidLook::water().absorption_per_m();
        assert!(water.max_element() < 1.0);
        let nan = LiquidLook {
            transmittance_rgb: [f32::NAN; 3],
            reference_depth_m: 0.0,
            ..LiquidLook::water()
        };
        assert!(nan.absorption_per_m().is_finite());
    }
}
