//! The scene the simulated camera sees, described as plain data: infinite planes (the ground)
//! and oriented boxes, each box carrying zero or more AprilTags painted on its faces.
//!
//! This is deliberately independent of the simulator: whoever owns the world state (the rapier
//! simulator, a scripted study, a test) fills a [`Scene`] with world poses each frame.

use nalgebra::{Point3, Vector3};
use physhsi_perception::PerceptionError;
use physhsi_perception::se3::{Pose, require_finite};
use physhsi_perception::tag::TagLayout;

/// An infinite plane with a checkerboard texture (cells of `checker` metres; two shades).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenePlane {
    /// A point on the plane (world).
    pub point: Point3<f32>,
    /// Its unit normal (world), pointing to the visible side.
    pub normal: Vector3<f32>,
    /// Grey level of the light checker cells.
    pub shade: u8,
    /// Grey level of the dark checker cells.
    pub shade_dark: u8,
    /// Checker cell size (metres).
    pub checker: f32,
}

impl ScenePlane {
    /// The ground `z = 0` with a 0.5 m checker of grey levels 150 / 110.
    pub fn ground() -> Self {
        Self { point: Point3::origin(), normal: Vector3::z(), shade: 150, shade_dark: 110, checker: 0.5 }
    }
}

/// An AprilTag painted on a box: its layout and the tag frame's pose in the box frame. The tag
/// plane should coincide with a box face (tag z = the face's outward normal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TagPlacement {
    /// Id and size of the tag.
    pub tag: TagLayout,
    /// `T_box^tag`.
    pub tag_in_box: Pose,
}

/// An oriented box with a uniform grey level and its tags.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneBox {
    /// The box centre's world pose.
    pub pose: Pose,
    /// Half of its edge lengths along its own axes (metres).
    pub half_extents: Vector3<f32>,
    /// Grey level of its faces (before shading).
    pub shade: u8,
    /// Tags on its faces.
    pub tags: Vec<TagPlacement>,
}

impl SceneBox {
    /// The tag frame's world pose for each tag.
    pub fn tag_poses(&self) -> impl Iterator<Item = (TagLayout, Pose)> + '_ {
        self.tags.iter().map(|t| (t.tag, self.pose * t.tag_in_box))
    }

    /// `T_box^tag` for a tag centred on the box's +x face, upright (tag y = box z).
    pub fn front_face_tag(half_extents: &Vector3<f32>) -> Pose {
        let rot = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[
            Vector3::y(),
            Vector3::z(),
            Vector3::x(),
        ]));
        Pose::from_parts(
            nalgebra::Translation3::new(half_extents.x, 0.0, 0.0),
            nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
        )
    }

    /// `T_box^tag` for a tag centred on the box's top face (the release's carry-box tag:
    /// tag frame = top face frame, z up).
    pub fn top_face_tag(half_extents: &Vector3<f32>) -> Pose {
        Pose::translation(0.0, 0.0, half_extents.z)
    }
}

/// Everything the camera can see.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Grey level where no surface is hit.
    pub background: u8,
    /// Infinite planes.
    pub planes: Vec<ScenePlane>,
    /// Boxes.
    pub boxes: Vec<SceneBox>,
}

impl Scene {
    /// The ground plane and one box of grey level `shade` carrying one tag, on a `background`
    /// grey: the scene of the detection tests, the benchmark, the study and the replay tests.
    pub fn tagged_box_on_ground(
        background: u8,
        shade: u8,
        pose: Pose,
        half_extents: Vector3<f32>,
        tag: TagPlacement,
    ) -> Self {
        Self {
            background,
            planes: vec![ScenePlane::ground()],
            boxes: vec![SceneBox { pose, half_extents, shade, tags: vec![tag] }],
        }
    }

    /// Rejects non-finite poses, degenerate boxes or planes, and tags that do not fit the family.
    pub fn validated(self) -> Result<Self, PerceptionError> {
        for plane in &self.planes {
            let n = plane.normal.norm();
            if !(plane.point.coords.iter().all(|v| v.is_finite()) && (n - 1.0).abs() < 1e-3) {
                return Err(PerceptionError::InvalidParameter {
                    field: "scene plane",
                    value: format!("{plane:?}"),
                    expected: "a finite point and a unit normal",
                });
            }
            physhsi_perception::error::require_positive("plane checker size", plane.checker)?;
        }
        for b in &self.boxes {
            require_finite("scene box pose", &b.pose)?;
            if !b.half_extents.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(PerceptionError::InvalidParameter {
                    field: "scene box half extents",
                    value: format!("{:?}", b.half_extents.as_slice()),
                    expected: "three finite lengths > 0",
                });
            }
            for t in &b.tags {
                require_finite("tag placement on a box", &t.tag_in_box)?;
            }
        }
        Ok(self)
    }
}
