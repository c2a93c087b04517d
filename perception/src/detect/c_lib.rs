//! The AprilTag 3 C library backend (through the `apriltag` crate), the measured reference.

use super::{GrayImage, TagDetection, library_pose_to_tag_in_camera};
use crate::camera::PinholeCamera;
use crate::error::PerceptionError;
use apriltag::{DetectorBuilder, Family, Image, TagParams};
use nalgebra::Point2;

const NAME: &str = "apriltag C";

/// A C detector: tag36h11, 1 corrected bit (the library's recommended setting), 1 thread,
/// decimation 2.
pub(super) struct CBackend {
    detector: apriltag::Detector,
}

impl CBackend {
    pub(super) fn new() -> Result<Self, PerceptionError> {
        let mut detector = DetectorBuilder::new()
            .add_family_bits(Family::tag_36h11(), 1)
            .build()
            .map_err(|e| PerceptionError::Detector { backend: NAME, reason: e.to_string() })?;
        detector.set_thread_number(1);
        detector.set_decimation(2.0);
        Ok(Self { detector })
    }

    pub(super) fn detect(
        &mut self,
        image: &GrayImage,
        camera: &PinholeCamera,
        tag_size: f32,
    ) -> Result<Vec<TagDetection>, PerceptionError> {
        let (w, h) = (image.width() as usize, image.height() as usize);
        let mut img = Image::zeros_with_stride(w, h, w)
            .map_err(|e| PerceptionError::Detector { backend: NAME, reason: e.to_string() })?;
        let stride = img.stride();
        let buf = img.as_slice_mut();
        for (row, src) in image.pixels().chunks_exact(w).enumerate() {
            buf[row * stride..row * stride + w].copy_from_slice(src);
        }
        let params = TagParams {
            tagsize: tag_size as f64,
            fx: camera.fx as f64,
            fy: camera.fy as f64,
            cx: camera.cx as f64,
            cy: camera.cy as f64,
        };
        let mut out = Vec::new();
        for det in self.detector.detect(&img) {
            let Some(pose) = det.estimate_tag_pose(&params) else {
                continue;
            };
            let r = pose.rotation();
            let t = pose.translation();
            let (r, t) = (r.data(), t.data());
            if r.len() != 9 || t.len() != 3 {
                continue;
            }
            let rows = [r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8]];
            let tag_in_camera = library_pose_to_tag_in_camera(NAME, rows, [t[0], t[1], t[2]])?;
            // The C library's corners already wrap counter-clockwise from the bottom-left.
            let corners = det.corners().map(|p| Point2::new(p[0] as f32, p[1] as f32));
            out.push(TagDetection {
                id: det.id() as u32,
                hamming: det.hamming() as u32,
                decision_margin: det.decision_margin(),
                corners,
                tag_in_camera,
            });
        }
        Ok(out)
    }
}
