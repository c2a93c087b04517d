//! A grayscale head-camera renderer: one ray per sub-pixel through the pinhole model, hitting
//! planes and boxes analytically, with tag36h11 textures on box faces, Lambert-style shading,
//! optional box blur and Gaussian pixel noise.
//!
//! The image follows the optical-frame convention of `physhsi_perception::camera` (pixel (0, 0)
//! top-left, x right, y down). Rendering is deterministic given the scene, the camera pose and
//! the random stream used for the noise.

use crate::scene::{Scene, SceneBox, ScenePlane};
use nalgebra::{Point3, Vector3};
use physhsi_perception::PerceptionError;
use physhsi_perception::camera::PinholeCamera;
use physhsi_perception::detect::GrayImage;
use physhsi_perception::se3::{Pose, require_finite};
use physhsi_perception::tag::{Tag36h11, TagCells, TagLayout};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;

/// Grey level of the tags' white cells before shading.
pub const TAG_WHITE: f32 = 235.0;
/// Grey level of the tags' black cells before shading.
pub const TAG_BLACK: f32 = 20.0;

/// Image-quality settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Sub-pixel samples per axis (1 = one ray per pixel; 2 = 4 rays, anti-aliased edges).
    pub supersampling: u32,
    /// Standard deviation of the additive Gaussian pixel noise (grey levels; 0 = none).
    pub noise_sigma: f32,
    /// Radius of the box blur applied before the noise (pixels; 0 = none).
    pub blur_radius: u32,
}

impl Default for RenderOptions {
    /// 2×2 supersampling, σ = 2 grey levels of noise, no blur.
    fn default() -> Self {
        Self { supersampling: 2, noise_sigma: 2.0, blur_radius: 0 }
    }
}

/// Renders [`Scene`]s seen by one camera model.
#[derive(Debug, Clone)]
pub struct Renderer {
    camera: PinholeCamera,
    options: RenderOptions,
    family: Tag36h11,
}

/// Direction the scene light comes from (world, unnormalised): above, slightly in front.
const LIGHT: [f32; 3] = [0.3, 0.2, 1.0];

struct PreparedTag {
    layout: TagLayout,
    box_to_tag: Pose,
    cells: TagCells,
}

struct PreparedBox<'a> {
    source: &'a SceneBox,
    world_to_box: Pose,
    tags: Vec<PreparedTag>,
    /// Pixel rectangle (u0, v0, u1, v1) outside which no ray can hit the box.
    bounds: (f32, f32, f32, f32),
}

impl Renderer {
    /// A renderer for `camera`, rejecting invalid options.
    pub fn new(camera: PinholeCamera, options: RenderOptions) -> Result<Self, PerceptionError> {
        let camera = camera.validated()?;
        if options.supersampling == 0 || options.supersampling > 8 {
            return Err(PerceptionError::InvalidParameter {
                field: "render supersampling",
                value: options.supersampling.to_string(),
                expected: "1 to 8 samples per axis",
            });
        }
        if !(options.noise_sigma.is_finite() && options.noise_sigma >= 0.0) {
            return Err(PerceptionError::InvalidParameter {
                field: "render noise_sigma",
                value: options.noise_sigma.to_string(),
                expected: "a finite number ≥ 0 (grey levels)",
            });
        }
        Ok(Self { camera, options, family: Tag36h11::new()? })
    }

    /// The camera model.
    pub fn camera(&self) -> &PinholeCamera {
        &self.camera
    }

    /// Renders `scene` from a camera whose optical frame has world pose `camera_in_world`;
    /// `rng` drives the pixel noise.
    pub fn render(
        &self,
        scene: &Scene,
        camera_in_world: &Pose,
        rng: &mut impl Rng,
    ) -> Result<GrayImage, PerceptionError> {
        let camera_in_world = require_finite("camera pose", camera_in_world)?;
        let boxes =
            scene.boxes.iter().map(|b| self.prepare(b, &camera_in_world)).collect::<Result<Vec<_>, _>>()?;
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        let n = self.options.supersampling;
        let mut pixels = vec![0f32; w * h];
        pixels.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
            for (u, out) in row.iter_mut().enumerate() {
                let mut sum = 0.0;
                for i in 0..n {
                    for j in 0..n {
                        let su = u as f32 + (j as f32 + 0.5) / n as f32;
                        let sv = v as f32 + (i as f32 + 0.5) / n as f32;
                        sum += self.shade_ray(scene, &boxes, &camera_in_world, su, sv);
                    }
                }
                *out = sum / (n * n) as f32;
            }
        });
        if self.options.blur_radius > 0 {
            box_blur(&mut pixels, w, h, self.options.blur_radius as usize);
        }
        let noise = (self.options.noise_sigma > 0.0)
            .then(|| Normal::new(0.0f32, self.options.noise_sigma))
            .transpose()
            .map_err(|e| PerceptionError::InvalidParameter {
                field: "render noise_sigma",
                value: e.to_string(),
                expected: "a valid standard deviation",
            })?;
        let bytes = pixels
            .into_iter()
            .map(|p| {
                let noisy = noise.map_or(p, |d| p + d.sample(rng));
                noisy.round().clamp(0.0, 255.0) as u8
            })
            .collect();
        GrayImage::new(self.camera.width, self.camera.height, bytes)
    }

    fn prepare<'a>(
        &self,
        b: &'a SceneBox,
        camera_in_world: &Pose,
    ) -> Result<PreparedBox<'a>, PerceptionError> {
        let tags = b
            .tags
            .iter()
            .map(|t| {
                Ok(PreparedTag {
                    layout: t.tag,
                    box_to_tag: t.tag_in_box.inverse(),
                    cells: self.family.cells(t.tag.id)?,
                })
            })
            .collect::<Result<Vec<_>, PerceptionError>>()?;
        let e = b.half_extents;
        let mut bounds = (f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
        let full = (0.0, 0.0, self.camera.width as f32, self.camera.height as f32);
        for k in 0..8 {
            let corner = Point3::new(
                if k & 1 == 0 { -e.x } else { e.x },
                if k & 2 == 0 { -e.y } else { e.y },
                if k & 4 == 0 { -e.z } else { e.z },
            );
            let in_camera = camera_in_world.inverse_transform_point(&(b.pose * corner));
            match self.camera.project(&in_camera) {
                Some(px) if in_camera.z > 1e-3 => {
                    bounds = (
                        bounds.0.min(px.x - 1.0),
                        bounds.1.min(px.y - 1.0),
                        bounds.2.max(px.x + 1.0),
                        bounds.3.max(px.y + 1.0),
                    );
                }
                // A corner behind the camera: the box may cover any part of the image.
                _ => {
                    bounds = full;
                    break;
                }
            }
        }
        Ok(PreparedBox { source: b, world_to_box: b.pose.inverse(), tags, bounds })
    }

    fn shade_ray(
        &self,
        scene: &Scene,
        boxes: &[PreparedBox<'_>],
        camera_in_world: &Pose,
        u: f32,
        v: f32,
    ) -> f32 {
        let origin = Point3::from(camera_in_world.translation.vector);
        let dir = camera_in_world.rotation * self.camera.ray(u, v);
        let mut best = f32::INFINITY;
        let mut shade = scene.background as f32;
        for plane in &scene.planes {
            if let Some(t) = hit_plane(plane, &origin, &dir)
                && t < best
            {
                best = t;
                shade = plane_shade(plane, &(origin + dir * t));
            }
        }
        for b in boxes {
            let (u0, v0, u1, v1) = b.bounds;
            if u < u0 || u > u1 || v < v0 || v > v1 {
                continue;
            }
            let o = b.world_to_box * origin;
            let d = b.world_to_box.rotation * dir;
            if let Some((t, normal)) = hit_box(&b.source.half_extents, &o, &d)
                && t < best
            {
                best = t;
                let p = o + d * t;
                let albedo = tag_albedo(&b.tags, &p).unwrap_or(b.source.shade as f32);
                let n_world = b.source.pose.rotation * normal;
                shade = albedo * lambert(&n_world);
            }
        }
        shade
    }
}

/// Ambient plus diffuse light factor for a surface normal.
fn lambert(normal: &Vector3<f32>) -> f32 {
    let light = Vector3::from(LIGHT).normalize();
    0.6 + 0.4 * normal.dot(&light).max(0.0)
}

fn hit_plane(plane: &ScenePlane, origin: &Point3<f32>, dir: &Vector3<f32>) -> Option<f32> {
    let denom = dir.dot(&plane.normal);
    if denom >= -1e-9 {
        return None;
    }
    let t = (plane.point - origin).dot(&plane.normal) / denom;
    (t > 1e-4).then_some(t)
}

fn plane_shade(plane: &ScenePlane, p: &Point3<f32>) -> f32 {
    // Checker coordinates in a basis of the plane.
    let helper = if plane.normal.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let a = plane.normal.cross(&helper).normalize();
    let b = plane.normal.cross(&a);
    let rel = p - plane.point;
    let i = (rel.dot(&a) / plane.checker).floor() as i64;
    let j = (rel.dot(&b) / plane.checker).floor() as i64;
    let base = if (i + j).rem_euclid(2) == 0 { plane.shade } else { plane.shade_dark };
    base as f32 * lambert(&plane.normal)
}

/// Slab test in the box frame: the entry distance and the outward normal of the entry face.
fn hit_box(half: &Vector3<f32>, o: &Point3<f32>, d: &Vector3<f32>) -> Option<(f32, Vector3<f32>)> {
    let mut t_near = f32::NEG_INFINITY;
    let mut t_far = f32::INFINITY;
    let mut normal = Vector3::zeros();
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if o[k].abs() > half[k] {
                return None;
            }
            continue;
        }
        let t1 = (-half[k] - o[k]) / d[k];
        let t2 = (half[k] - o[k]) / d[k];
        let (ta, tb) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
        if ta > t_near {
            t_near = ta;
            normal = Vector3::zeros();
            normal[k] = -d[k].signum();
        }
        t_far = t_far.min(tb);
    }
    (t_near <= t_far && t_near > 1e-4).then_some((t_near, normal))
}

/// The tag cell colour at a point on a box surface (box frame), if a tag covers it.
fn tag_albedo(tags: &[PreparedTag], p: &Point3<f32>) -> Option<f32> {
    tags.iter().find_map(|t| {
        let q = t.box_to_tag * p;
        if q.z.abs() > 1e-3 {
            return None;
        }
        let (row, col) = t.layout.cell_at(q.x, q.y)?;
        Some(if t.cells[row][col] { TAG_WHITE } else { TAG_BLACK })
    })
}

/// In-place separable box blur of radius `r` (edges clamp).
fn box_blur(pixels: &mut [f32], w: usize, h: usize, r: usize) {
    let mut tmp = vec![0f32; pixels.len()];
    let k = (2 * r + 1) as f32;
    for y in 0..h {
        for x in 0..w {
            let s: f32 = (0..=2 * r).map(|i| pixels[y * w + (x + i).saturating_sub(r).min(w - 1)]).sum();
            tmp[y * w + x] = s / k;
        }
    }
    for y in 0..h {
        for x in 0..w {
            let s: f32 = (0..=2 * r).map(|i| tmp[(y + i).saturating_sub(r).min(h - 1) * w + x]).sum();
            pixels[y * w + x] = s / k;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_test_finds_the_entry_face() {
        let half = Vector3::new(0.5, 0.5, 0.5);
        let hit = hit_box(&half, &Point3::new(-2.0, 0.1, 0.0), &Vector3::x()).unwrap();
        assert!((hit.0 - 1.5).abs() < 1e-6);
        assert_eq!(hit.1, Vector3::new(-1.0, 0.0, 0.0));
        assert!(hit_box(&half, &Point3::new(-2.0, 0.6, 0.0), &Vector3::x()).is_none());
        assert!(hit_box(&half, &Point3::new(2.0, 0.0, 0.0), &Vector3::x()).is_none());
    }

    #[test]
    fn box_blur_preserves_a_constant_and_smooths_a_step() {
        let mut flat = vec![100.0f32; 25];
        box_blur(&mut flat, 5, 5, 1);
        assert!(flat.iter().all(|p| (p - 100.0).abs() < 1e-4));
        let mut step: Vec<f32> = (0..25).map(|i| if i % 5 < 2 { 0.0 } else { 90.0 }).collect();
        box_blur(&mut step, 5, 5, 1);
        assert!((step[1] - 30.0).abs() < 1e-4 && (step[2] - 60.0).abs() < 1e-4, "{step:?}");
    }
}
