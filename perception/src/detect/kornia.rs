//! The kornia-apriltag backend (pure Rust).

use super::{GrayImage, TagDetection, library_pose_to_tag_in_camera};
use crate::camera::PinholeCamera;
use crate::error::PerceptionError;
use kornia_apriltag::{AprilTagDecoder, DecodeTagsConfig, family::TagFamilyKind};
use kornia_image::{Image, ImageSize};
use nalgebra::Point2;

const NAME: &str = "kornia-apriltag";
/// Orthogonal-iteration steps of the planar pose refinement (the library's default).
const POSE_ITERATIONS: usize = 50;

fn fail(e: impl std::fmt::Display) -> PerceptionError {
    PerceptionError::Detector { backend: NAME, reason: e.to_string() }
}

/// A kornia decoder built for one image size.
pub(super) struct KorniaBackend {
    decoder: AprilTagDecoder,
    intrinsics: kornia_3d::camera::PinholeCamera,
}

impl KorniaBackend {
    pub(super) fn new(camera: &PinholeCamera) -> Result<Self, PerceptionError> {
        let config = DecodeTagsConfig::new(vec![TagFamilyKind::Tag36H11]).map_err(fail)?;
        let size = ImageSize { width: camera.width as usize, height: camera.height as usize };
        let decoder = AprilTagDecoder::new(config, size).map_err(fail)?;
        let intrinsics = kornia_3d::camera::PinholeCamera {
            fx: camera.fx as f64,
            fy: camera.fy as f64,
            cx: camera.cx as f64,
            cy: camera.cy as f64,
            k1: 0.0,
            k2: 0.0,
            p1: 0.0,
            p2: 0.0,
        };
        Ok(Self { decoder, intrinsics })
    }

    pub(super) fn detect(
        &mut self,
        image: &GrayImage,
        _camera: &PinholeCamera,
        tag_size: f32,
    ) -> Result<Vec<TagDetection>, PerceptionError> {
        let size = ImageSize { width: image.width() as usize, height: image.height() as usize };
        let img = Image::<u8, 1>::new(size, image.pixels().to_vec()).map_err(fail)?;
        let found = self.decoder.decode(&img).map_err(fail)?;
        let mut out = Vec::with_capacity(found.len());
        for det in found {
            let Ok(pair) = det.estimate_pose(&self.intrinsics, tag_size as f64, POSE_ITERATIONS) else {
                continue;
            };
            if !pair.best.error.is_finite() {
                continue;
            }
            let r = pair.best.pose.rotation;
            // glam matrices are column-major: col(j)[i] is row i, column j.
            let rows = [
                r.x_axis.x, r.y_axis.x, r.z_axis.x, r.x_axis.y, r.y_axis.y, r.z_axis.y, r.x_axis.z,
                r.y_axis.z, r.z_axis.z,
            ];
            let t = pair.best.pose.translation;
            let tag_in_camera = library_pose_to_tag_in_camera(NAME, rows, [t.x, t.y, t.z])?;
            // kornia orders corners [TR, BR, BL, TL] in the image; ours are BL, BR, TR, TL.
            let c = det.quad.corners;
            let corners = [2, 1, 0, 3].map(|i| Point2::new(c[i].x, c[i].y));
            out.push(TagDetection {
                id: u32::from(det.id),
                hamming: u32::from(det.hamming),
                decision_margin: det.decision_margin,
                corners,
                tag_in_camera,
            });
        }
        self.decoder.clear();
        Ok(out)
    }
}
