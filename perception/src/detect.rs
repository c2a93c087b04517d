//! AprilTag tag36h11 detection with pose, on real grayscale pixels.
//!
//! Two backends behind one [`TagDetector`]:
//! * [`DetectorBackend::Kornia`]: kornia-apriltag 0.2.0, pure Rust (the production choice; see
//!   `docs/perception.md` for the measurement behind it);
//! * [`DetectorBackend::AprilTagC`]: the AprilTag 3 C library (3.4.5, vendored by the `apriltag`
//!   crate and compiled with `cc`), the reference the benchmark compares against.
//!
//! Both run single-threaded with decimation 2 and report, per tag, its corners in pixels (order
//! of [`crate::tag::TagLayout::corners`]) and `T_c^tag`, the tag frame ([`crate::tag`]) in the
//! camera's optical frame. The libraries' own frames (x right, y down, z into the tag) are turned
//! into the project's tag frame by a rotation of π about x.

mod c_lib;
mod kornia;

use crate::camera::PinholeCamera;
use crate::error::{PerceptionError, require_positive};
use crate::se3::Pose;
use nalgebra::{Matrix3, Point2, Rotation3, Translation3, UnitQuaternion, Vector3};

/// An 8-bit grayscale image, row-major, no padding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrayImage {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
}

impl GrayImage {
    /// Wraps a pixel buffer of `width × height` bytes.
    pub fn new(width: u32, height: u32, pixels: Vec<u8>) -> Result<Self, PerceptionError> {
        if width == 0 || height == 0 {
            return Err(PerceptionError::InvalidImage { reason: format!("{width}×{height} has no pixels") });
        }
        let expected = width as usize * height as usize;
        if pixels.len() != expected {
            return Err(PerceptionError::InvalidImage {
                reason: format!(
                    "{width}×{height} needs {expected} bytes of mono8 data, got {}",
                    pixels.len()
                ),
            });
        }
        Ok(Self { width, height, pixels })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, row-major.
    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }

    /// Gives the pixel buffer back.
    pub fn into_pixels(self) -> Vec<u8> {
        self.pixels
    }
}

/// One detected tag.
#[derive(Debug, Clone, PartialEq)]
pub struct TagDetection {
    /// The tag36h11 id.
    pub id: u32,
    /// Number of corrected bit errors.
    pub hamming: u32,
    /// The library's decision margin (higher = more confident).
    pub decision_margin: f32,
    /// Corners of the black square in pixels, in the order of
    /// [`crate::tag::TagLayout::corners`].
    pub corners: [Point2<f32>; 4],
    /// `T_c^tag`: the tag frame in the optical frame.
    pub tag_in_camera: Pose,
}

/// Which library detects the tags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DetectorBackend {
    /// kornia-apriltag 0.2.0 (pure Rust).
    Kornia,
    /// The AprilTag 3 C library through the `apriltag` crate.
    AprilTagC,
}

impl DetectorBackend {
    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Kornia => "kornia-apriltag 0.2.0",
            Self::AprilTagC => "apriltag C 3.4.5",
        }
    }
}

enum Backend {
    Kornia(Box<kornia::KorniaBackend>),
    AprilTagC(c_lib::CBackend),
}

/// A tag36h11 detector for one camera and one tag size.
pub struct TagDetector {
    backend: Backend,
    kind: DetectorBackend,
    camera: PinholeCamera,
    tag_size: f32,
}

impl std::fmt::Debug for TagDetector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TagDetector")
            .field("backend", &self.kind)
            .field("camera", &self.camera)
            .field("tag_size", &self.tag_size)
            .finish()
    }
}

impl TagDetector {
    /// Builds a detector for images of `camera`'s size and tags whose black square measures
    /// `tag_size` metres.
    pub fn new(kind: DetectorBackend, camera: PinholeCamera, tag_size: f32) -> Result<Self, PerceptionError> {
        let camera = camera.validated()?;
        let tag_size = require_positive("tag size", tag_size)?;
        let backend = match kind {
            DetectorBackend::Kornia => Backend::Kornia(Box::new(kornia::KorniaBackend::new(&camera)?)),
            DetectorBackend::AprilTagC => Backend::AprilTagC(c_lib::CBackend::new()?),
        };
        Ok(Self { backend, kind, camera, tag_size })
    }

    /// Which library this detector uses.
    pub fn backend(&self) -> DetectorBackend {
        self.kind
    }

    /// The camera the detector was built for.
    pub fn camera(&self) -> &PinholeCamera {
        &self.camera
    }

    /// Detects every tag36h11 tag in `image` (which must have the camera's size).
    pub fn detect(&mut self, image: &GrayImage) -> Result<Vec<TagDetection>, PerceptionError> {
        if image.width() != self.camera.width || image.height() != self.camera.height {
            return Err(PerceptionError::ImageSizeMismatch {
                width: self.camera.width,
                height: self.camera.height,
                got_width: image.width(),
                got_height: image.height(),
            });
        }
        match &mut self.backend {
            Backend::Kornia(k) => k.detect(image, &self.camera, self.tag_size),
            Backend::AprilTagC(c) => c.detect(image, &self.camera, self.tag_size),
        }
    }
}

/// Converts a pose reported in the libraries' tag frame (x right, y down, z into the tag; f64,
/// row-major rotation) into `T_c^tag` in the project's tag frame, rejecting non-finite values.
fn library_pose_to_tag_in_camera(
    backend: &'static str,
    rotation_row_major: [f64; 9],
    translation: [f64; 3],
) -> Result<Pose, PerceptionError> {
    if rotation_row_major.iter().chain(&translation).any(|v| !v.is_finite()) {
        return Err(PerceptionError::Detector {
            backend,
            reason: format!("non-finite pose {rotation_row_major:?} {translation:?}"),
        });
    }
    let m = Matrix3::from_row_slice(&rotation_row_major.map(|v| v as f32));
    let library = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&m));
    let flip = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f32::consts::PI);
    let t = Vector3::new(translation[0], translation[1], translation[2]).map(|v| v as f32);
    Ok(Pose::from_parts(Translation3::from(t), library * flip))
}
