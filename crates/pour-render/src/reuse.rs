//! Samples kept from one frame to the next while only the liquid (or the particles)
//! moves: in a run the camera, the solids and the floor stay put, and most of a frame's
//! samples never meet the liquid — the floor, the sky and most of the glass look the
//! same in every frame, and tracing them again was most of a frame's time.
//!
//! Why reuse gives the same bytes: glass does not bend rays and every reflection reads
//! the sky, so a camera sample follows one straight line until it reaches the floor,
//! the sky or an opaque solid, and the floor adds one shadow ray towards the light.
//! Where neither that line nor that shadow ray can meet the liquid or a particle
//! ([`crate::accel::MeshAccel::may_meet`], which errs only towards "may"), every query
//! the tracer makes of them finds nothing, and the tracer computes exactly what it
//! computes without them: the value kept from an earlier frame. Samples that met an
//! opaque solid (whose shadow ray leaves the line) are not kept. So a frame's pixels do
//! not depend on what was kept before, nor on the number of threads.
//!
//! The last frame's samples are held in one process-wide slot, keyed by the camera,
//! the floor and the solids (compared bit for bit): a frame of another scene or view
//! replaces them.

use crate::camera::Camera;
use crate::contact::Contact;
use crate::solid_accel::SolidAccel;
use crate::solids::{SolidMaterial, SolidSurface};
use glam::Vec3;
use pour_sph::surface::TriangleMesh;
use std::borrow::Cow;
use std::sync::Mutex;

/// A traced sample: display colour and the code of the surfaces it met.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Kept {
    pub colour: Vec3,
    /// 0 where the sample has not been traced (a traced one always met something).
    pub code: u32,
}

const UNTRACED: Kept = Kept {
    colour: Vec3::ZERO,
    code: 0,
};

/// A sample traced in this frame that can be kept: pixel index, sample index (0 the
/// centre, 1–4 the rotated grid), value.
pub(crate) type Fresh = (u32, u8, Kept);

/// What stays the same from frame to frame while only the liquid moves: the solids'
/// hierarchy, the floor's contact field and the samples that met neither.
pub(crate) struct Still {
    solids: Vec<SolidSurface<'static>>,
    floor_z_bits: u32,
    camera: Camera,
    /// The solids ready for ray queries (`None` without any valid triangle).
    pub accel: Option<SolidAccel>,
    /// The floor's distances to the solids.
    pub contact: Option<Contact>,
    width_px: usize,
    pixels: usize,
    /// The centre sample of each pixel, row by row (empty until samples are kept).
    centre: Vec<Kept>,
    /// Each pixel's entry in `grid`, or `u32::MAX` if none.
    slot: Vec<u32>,
    /// The four rotated-grid samples of pixels that have any kept.
    grid: Vec<[Kept; 4]>,
}

/// The last frame's [`Still`], for the next frame to take.
static LAST: Mutex<Option<Still>> = Mutex::new(None);

impl Still {
    /// The kept part of the last frame if it had this camera, floor and solids, else a
    /// new one (its hierarchy and contact field built, no samples).
    pub(crate) fn take(camera: &Camera, solids: &[SolidSurface<'_>], floor_z: f32) -> Still {
        let last = LAST.lock().ok().and_then(|mut slot| slot.take());
        match last {
            Some(s) if s.holds(camera, solids, floor_z) => s,
            _ => Still::new(camera, solids, floor_z),
        }
    }

    /// Keeps this for the next frame.
    pub(crate) fn put_back(self) {
        if let Ok(mut slot) = LAST.lock() {
            *slot = Some(self);
        }
    }

    /// Nothing kept yet, for these solids seen by `camera` above a floor at `floor_z`.
    pub(crate) fn new(camera: &Camera, solids: &[SolidSurface<'_>], floor_z: f32) -> Still {
        let accel = SolidAccel::new(solids);
        let contact = accel.as_ref().and_then(|a| Contact::new(a, floor_z));
        let pixels = camera.width_px as usize * camera.height_px as usize;
        Still {
            solids: solids
                .iter()
                .map(|s| SolidSurface {
                    mesh: Cow::Owned(s.mesh.as_ref().clone()),
                    material: s.material,
                    exact: s.exact,
                })
                .collect(),
            floor_z_bits: floor_z.to_bits(),
            camera: *camera,
            accel,
            contact,
            width_px: camera.width_px as usize,
            pixels,
            centre: Vec::new(),
            slot: Vec::new(),
            grid: Vec::new(),
        }
    }

    fn holds(&self, camera: &Camera, solids: &[SolidSurface<'_>], floor_z: f32) -> bool {
        self.floor_z_bits == floor_z.to_bits()
            && same_camera(&self.camera, camera)
            && self.solids.len() == solids.len()
            && self.solids.iter().zip(solids).all(|(a, b)| {
                // An exact shape equal as numbers is the same wall (a NaN never is).
                same_material(a.material, b.material)
                    && same_mesh(&a.mesh, &b.mesh)
                    && a.exact == b.exact
            })
    }

    /// Sample `k` of pixel `(x, y)` if kept.
    pub(crate) fn get(&self, x: usize, y: usize, k: usize) -> Option<Kept> {
        let p = y * self.width_px + x;
        let kept = if k == 0 {
            *self.centre.get(p)?
        } else {
            let slot = *self.slot.get(p)?;
            self.grid.get(slot as usize)?[k - 1]
        };
        (kept.code != 0).then_some(kept)
    }

    /// Keeps the samples traced in a frame.
    pub(crate) fn keep(&mut self, fresh: impl IntoIterator<Item = Fresh>) {
        if self.centre.is_empty() {
            self.centre = vec![UNTRACED; self.pixels];
            self.slot = vec![u32::MAX; self.pixels];
        }
        for (p, k, kept) in fresh {
            let p = p as usize;
            if p >= self.centre.len() {
                continue;
            }
            match k {
                0 => self.centre[p] = kept,
                1..=4 => {
                    if self.slot[p] == u32::MAX {
                        self.slot[p] = self.grid.len() as u32;
                        self.grid.push([UNTRACED; 4]);
                    }
                    self.grid[self.slot[p] as usize][k as usize - 1] = kept;
                }
                _ => {}
            }
        }
    }
}

fn same_camera(a: &Camera, b: &Camera) -> bool {
    let bits = |c: &Camera| {
        [c.eye_m, c.forward, c.right, c.up]
            .map(|v| v.to_array().map(f32::to_bits))
            .concat()
    };
    bits(a) == bits(b)
        && a.tan_half_fov.to_bits() == b.tan_half_fov.to_bits()
        && (a.width_px, a.height_px) == (b.width_px, b.height_px)
}

fn same_material(a: SolidMaterial, b: SolidMaterial) -> bool {
    match (a, b) {
        (SolidMaterial::Glass, SolidMaterial::Glass) => true,
        (
            SolidMaterial::Opaque {
                colour_linear_rgb: x,
            },
            SolidMaterial::Opaque {
                colour_linear_rgb: y,
            },
        ) => x.map(f32::to_bits) == y.map(f32::to_bits),
        _ => false,
    }
}

/// Bit for bit, so that a vertex at −0 is not taken for one at +0.
fn same_mesh(a: &TriangleMesh, b: &TriangleMesh) -> bool {
    let same = |u: &[Vec3], v: &[Vec3]| {
        u.len() == v.len()
            && u.iter()
                .zip(v)
                .all(|(p, q)| p.to_array().map(f32::to_bits) == q.to_array().map(f32::to_bits))
    };
    a.triangles == b.triangles && same(&a.vertices, &b.vertices) && same(&a.normals, &b.normals)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::MeshAccel;
    use crate::shading::{Environment, Liquid, Scene};
    use crate::{Antialiasing, LiquidLook, RenderSettings, render_scene, rest::liquid_at_rest};
    use pour_sph::scene::CameraConfig;
    use pour_sph::vessel::{Vessel, VesselShape};

    /// Frames of a filling glass beside an opaque bowl, with a drop falling past the
    /// bowl: each one rendered with the samples kept from the frames before it is the
    /// same, byte for byte, as rendered from nothing, and later frames trace fewer
    /// samples.
    #[test]
    fn reused_samples_give_the_same_bytes() {
        let glass = Vessel {
            shape: VesselShape::Glass {
                radius_m: 0.1,
                height_m: 0.25,
            },
            position_m: Vec3::ZERO,
            wall_thickness_m: 0.01,
        };
        let bowl = Vessel {
            shape: VesselShape::Bowl { radius_m: 0.08 },
            position_m: Vec3::new(0.25, 0.05, 0.0),
            wall_thickness_m: 0.01,
        };
        let solids = [
            SolidSurface::from_vessel(&glass),
            SolidSurface::opaque(Cow::Owned(bowl.wall_mesh(48)), [0.6, 0.5, 0.2]),
        ];
        let small = Vessel {
            shape: VesselShape::Cube {
                width_m: 0.04,
                height_m: 0.04,
            },
            position_m: Vec3::ZERO,
            wall_thickness_m: 0.002,
        };
        let droplet = |at: Vec3| {
            let mut m = liquid_at_rest(&small, 0.6 * small.capacity());
            m.vertices.iter_mut().for_each(|v| *v += at);
            m
        };
        let mut frames: Vec<Option<TriangleMesh>> = vec![None];
        for (fill, z) in [(0.2, 0.35), (0.3, 0.25), (0.35, 0.12), (0.35, 0.02)] {
            let mut m = liquid_at_rest(&glass, fill * glass.capacity());
            let d = droplet(Vec3::new(0.25, 0.05, z));
            let base = m.vertices.len() as u32;
            m.vertices.extend(&d.vertices);
            m.normals.extend(&d.normals);
            m.triangles
                .extend(d.triangles.iter().map(|t| t.map(|k| k + base)));
            frames.push(Some(m));
        }
        let floor_z = -0.01;
        for aa in [Antialiasing::Adaptive, Antialiasing::Full] {
            let settings = RenderSettings {
                camera: CameraConfig {
                    width_px: Some(160),
                    height_px: Some(120),
                    ..Default::default()
                },
                antialiasing: aa,
                frame_box_m: None,
            };
            let camera = settings.camera_for_solids(&solids);
            let mut still = Still::new(&camera, &solids, floor_z);
            let mut kept = Vec::new();
            for mesh in &frames {
                let scene = Scene {
                    solids: still.accel.as_ref(),
                    contact: still.contact.as_ref(),
                    liquid: mesh
                        .as_ref()
                        .map(|m| Liquid::new(MeshAccel::new(m), &LiquidLook::red_wine())),
                    spheres: None,
                    env: Environment::new(camera.forward, floor_z),
                };
                let (fresh_image, _) = render_scene(&scene, &camera, aa, None);
                let (image, fresh) = render_scene(&scene, &camera, aa, Some(&still));
                assert_eq!(image, fresh_image, "{aa:?}");
                kept.push(fresh.len());
                drop(scene);
                still.keep(fresh);
            }
            // The first frame keeps most samples; later ones keep only those not kept yet.
            assert!(kept[0] > 10_000, "{kept:?}");
            assert!(kept[1..].iter().all(|&n| n < kept[0] / 4), "{kept:?}");
        }
        let camera = RenderSettings::default().camera_for_solids(&solids);
        let still = Still::new(&camera, &solids, floor_z);
        assert!(still.holds(&camera, &solids, floor_z));
        assert!(!still.holds(&camera, &solids, floor_z + 1e-3));
        assert!(!still.holds(&camera, &solids[..1], floor_z));
        let mut moved = solids[0].clone();
        moved.mesh.to_mut().vertices[0].x += 1e-6;
        assert!(!still.holds(&camera, &[moved, solids[1].clone()], floor_z));
    }
}
