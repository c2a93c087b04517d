//! Scene primitives (boxes, spheres, cylinders, capsules) grouped into entities, and their
//! translation to `foxglove.SceneEntity`.
//!
//! An entity has a stable `id`: publishing an entity with the same id on the same topic replaces
//! the previous one in Foxglove, so moving objects update in place; ids that must disappear are
//! sent as deletions (see [`crate::Recorder::scene_update`] and
//! [`crate::Recorder::scene_snapshot`]). Cylinders and capsules have their axis along the
//! primitive's local z (Foxglove's cylinder convention). Foxglove has no capsule primitive; a
//! capsule is drawn exactly as the union of a cylinder and two spheres at its segment ends.

use foxglove::messages::{Color as FoxColor, CubePrimitive, CylinderPrimitive, SceneEntity, SpherePrimitive};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::convert::{pose_to_foxglove, vector_to_foxglove};
use crate::error::{Result, invalid};
use crate::time::Time;

/// An RGBA colour, each channel in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Color {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Alpha (1 = opaque).
    pub a: f32,
}

impl Color {
    /// An opaque colour.
    pub const fn rgb(r: f32, g: f32, b: f32) -> Self {
        Color { r, g, b, a: 1.0 }
    }
    /// A colour with transparency.
    pub const fn rgba(r: f32, g: f32, b: f32, a: f32) -> Self {
        Color { r, g, b, a }
    }
    /// Mid grey, the default for the robot's collision shapes.
    pub const GREY: Color = Color::rgb(0.6, 0.6, 0.6);
    /// Wood brown, for chairs, beds and platforms.
    pub const BROWN: Color = Color::rgb(0.55, 0.35, 0.2);
    /// Cardboard, for carried boxes.
    pub const CARDBOARD: Color = Color::rgb(0.8, 0.65, 0.4);
    /// Green, for targets and estimates.
    pub const GREEN: Color = Color::rgb(0.2, 0.8, 0.3);
    /// Red, for errors and flagged states.
    pub const RED: Color = Color::rgb(0.9, 0.15, 0.1);

    fn to_foxglove(self, field: &str) -> Result<FoxColor> {
        let channels = [self.r, self.g, self.b, self.a];
        if channels.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return Err(invalid(
                format!("{field} colour"),
                format!("got {self:?}; expected every channel in [0, 1]"),
            ));
        }
        Ok(FoxColor {
            r: f64::from(self.r),
            g: f64::from(self.g),
            b: f64::from(self.b),
            a: f64::from(self.a),
        })
    }
}

/// The geometry of one primitive, centred on the primitive's pose; lengths in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A rectangular box with full edge lengths `size` along its local x, y, z.
    Box {
        /// Full edge lengths (not half-extents).
        size: Vector3<f32>,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius: f32,
    },
    /// A cylinder whose axis is the local z.
    Cylinder {
        /// Radius.
        radius: f32,
        /// Full length along z.
        height: f32,
    },
    /// A capsule whose segment runs along the local z from `-half_height` to `+half_height`,
    /// capped by hemispheres of `radius` (total length `2·half_height + 2·radius`).
    Capsule {
        /// Radius of the cylinder and the caps.
        radius: f32,
        /// Half the length of the inner segment (rapier's `half_height`).
        half_height: f32,
    },
}

impl Shape {
    fn validate(&self, field: &str) -> Result<()> {
        let lengths: Vec<(&str, f32)> = match *self {
            Shape::Box { size } => vec![("size.x", size.x), ("size.y", size.y), ("size.z", size.z)],
            Shape::Sphere { radius } => vec![("radius", radius)],
            Shape::Cylinder { radius, height } => vec![("radius", radius), ("height", height)],
            Shape::Capsule { radius, half_height } => vec![("radius", radius), ("half_height", half_height)],
        };
        for (name, value) in lengths {
            if !value.is_finite() || value < 0.0 {
                return Err(invalid(
                    format!("{field} {name}"),
                    format!("got {value}; expected a finite length ≥ 0 m"),
                ));
            }
        }
        Ok(())
    }
}

/// One shape with its pose in the entity's frame and its colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitive {
    /// The geometry.
    pub shape: Shape,
    /// Pose of the shape's centre in the entity's frame.
    pub pose: Isometry3<f32>,
    /// Colour.
    pub color: Color,
}

impl Primitive {
    /// A primitive of `shape` at `pose` in the entity frame.
    pub fn new(shape: Shape, pose: Isometry3<f32>, color: Color) -> Self {
        Primitive { shape, pose, color }
    }

    /// A capsule around the segment from `a` to `b` (entity-frame points) with `radius`;
    /// a degenerate segment gives a sphere-shaped capsule with half-height 0.
    pub fn capsule_between(a: Point3<f32>, b: Point3<f32>, radius: f32, color: Color) -> Self {
        let axis = b - a;
        let length = axis.norm();
        let rotation = if length > f32::EPSILON {
            UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                // `axis` is anti-parallel to z: any half-turn about a horizontal axis works.
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f32::consts::PI)
            })
        } else {
            UnitQuaternion::identity()
        };
        let centre = nalgebra::center(&a, &b);
        Primitive {
            shape: Shape::Capsule { radius, half_height: 0.5 * length },
            pose: Isometry3::from_parts(Translation3::from(centre.coords), rotation),
            color,
        }
    }
}

/// A named group of primitives sharing one frame of reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Entity {
    /// Identifier, unique on its topic; re-publishing the id replaces the entity.
    pub id: String,
    /// Frame the primitive poses are expressed in (a frame of the transform tree).
    pub frame_id: String,
    /// True: the entity follows `frame_id` when its transform changes (robot links, objects
    /// with their own frame). False: it stays where it was drawn in the fixed frame.
    pub frame_locked: bool,
    /// The shapes.
    pub primitives: Vec<Primitive>,
}

impl Entity {
    /// An empty, frame-locked entity.
    pub fn new(id: impl Into<String>, frame_id: impl Into<String>) -> Self {
        Entity { id: id.into(), frame_id: frame_id.into(), frame_locked: true, primitives: Vec::new() }
    }

    /// This entity with one more primitive.
    pub fn with(mut self, primitive: Primitive) -> Self {
        self.primitives.push(primitive);
        self
    }

    /// The Foxglove entity, stamped `time`; fails on negative or non-finite sizes and colours
    /// outside [0, 1].
    pub fn to_foxglove(&self, time: Time) -> Result<SceneEntity> {
        if self.id.is_empty() {
            return Err(invalid(
                "scene entity id",
                format!("entity in frame `{}` has an empty id", self.frame_id),
            ));
        }
        let mut entity = SceneEntity {
            timestamp: Some(time.to_foxglove()),
            frame_id: self.frame_id.clone(),
            id: self.id.clone(),
            frame_locked: self.frame_locked,
            ..SceneEntity::default()
        };
        for (index, primitive) in self.primitives.iter().enumerate() {
            let field = format!("scene entity `{}` primitive {index}", self.id);
            primitive.shape.validate(&field)?;
            let color = Some(primitive.color.to_foxglove(&field)?);
            let pose = &primitive.pose;
            match primitive.shape {
                Shape::Box { size } => entity.cubes.push(CubePrimitive {
                    pose: Some(pose_to_foxglove(pose)),
                    size: Some(vector_to_foxglove(&size)),
                    color,
                }),
                Shape::Sphere { radius } => entity.spheres.push(sphere(pose, radius, color)),
                Shape::Cylinder { radius, height } => {
                    entity.cylinders.push(cylinder(pose, radius, height, color));
                }
                Shape::Capsule { radius, half_height } => {
                    entity.cylinders.push(cylinder(pose, radius, 2.0 * half_height, color));
                    for end in [-half_height, half_height] {
                        let cap = pose * Translation3::new(0.0, 0.0, end);
                        entity.spheres.push(sphere(&cap, radius, color));
                    }
                }
            }
        }
        Ok(entity)
    }
}

fn sphere(pose: &Isometry3<f32>, radius: f32, color: Option<FoxColor>) -> SpherePrimitive {
    let diameter = 2.0 * radius;
    SpherePrimitive {
        pose: Some(pose_to_foxglove(pose)),
        size: Some(vector_to_foxglove(&Vector3::repeat(diameter))),
        color,
    }
}

fn cylinder(pose: &Isometry3<f32>, radius: f32, height: f32, color: Option<FoxColor>) -> CylinderPrimitive {
    let diameter = 2.0 * radius;
    CylinderPrimitive {
        pose: Some(pose_to_foxglove(pose)),
        size: Some(vector_to_foxglove(&Vector3::new(diameter, diameter, height))),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convert::pose_from_foxglove;

    #[test]
    fn capsule_becomes_cylinder_and_two_end_spheres() {
        let a = Point3::new(0.0, 0.0, 0.0);
        let b = Point3::new(0.0, 0.4, 0.0);
        let entity = Entity::new("left_shin", "left_knee_link").with(Primitive::capsule_between(
            a,
            b,
            0.05,
            Color::GREY,
        ));
        let fox = entity.to_foxglove(Time::ZERO).expect("valid entity");
        assert_eq!(fox.cylinders.len(), 1);
        assert_eq!(fox.spheres.len(), 2);
        let size = fox.cylinders[0].size.expect("size");
        assert!((size.x - 0.1).abs() < 1e-6 && (size.z - 0.4).abs() < 1e-6);
        // The sphere centres must sit on the segment's end points.
        let mut ends: Vec<Vector3<f32>> = fox
            .spheres
            .iter()
            .map(|s| pose_from_foxglove(&s.pose.expect("pose")).expect("valid pose").translation.vector)
            .collect();
        ends.sort_by(|p, q| p.y.total_cmp(&q.y));
        assert!((ends[0] - a.coords).norm() < 1e-6, "{ends:?}");
        assert!((ends[1] - b.coords).norm() < 1e-6, "{ends:?}");
        assert!((fox.spheres[0].size.expect("size").x - 0.1).abs() < 1e-6);
    }

    #[test]
    fn capsule_pointing_down_is_handled() {
        let prim = Primitive::capsule_between(
            Point3::new(0.0, 0.0, 1.0),
            Point3::new(0.0, 0.0, 0.0),
            0.1,
            Color::GREY,
        );
        let axis = prim.pose.rotation * Vector3::z();
        assert!((axis - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-6, "{axis:?}");
        assert_eq!(prim.shape, Shape::Capsule { radius: 0.1, half_height: 0.5 });
    }

    #[test]
    fn bad_sizes_colours_and_ids_are_rejected() {
        let negative = Entity::new("chair", "world").with(Primitive::new(
            Shape::Sphere { radius: -1.0 },
            Isometry3::identity(),
            Color::BROWN,
        ));
        let err = negative.to_foxglove(Time::ZERO).expect_err("negative radius");
        assert!(err.to_string().contains("radius"), "{err}");
        let bright = Entity::new("chair", "world").with(Primitive::new(
            Shape::Box { size: Vector3::repeat(0.5) },
            Isometry3::identity(),
            Color::rgb(2.0, 0.0, 0.0),
        ));
        assert!(bright.to_foxglove(Time::ZERO).is_err());
        assert!(Entity::new("", "world").to_foxglove(Time::ZERO).is_err());
    }
}
