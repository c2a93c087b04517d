//! Scene objects: static boxes (platforms, chairs, beds) and dynamic boxes (the carried box).

use super::World;
use super::state::ObjectState;
use crate::convert::{pose_na, pose_rp, vec_na, vec_rp};
use crate::error::{Result, SimError};
use crate::model::CollisionGroup;
use physhsi_math::{Quat, Vec3};
use rapier3d::prelude::*;

/// Handle of a scene object inside one world (ids are dense, in insertion order, so worlds built
/// the same way share ids).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjectId(pub usize);

/// How an object was created (kept so the world can be rebuilt identically).
#[derive(Debug, Clone)]
pub(crate) struct ObjectSpec {
    pub name: String,
    pub half_extents: Vec3,
    /// `None` for a static box, `Some(density)` for a dynamic one.
    pub density: Option<f32>,
    pub pos: Vec3,
    pub rot: Quat,
    pub friction: f32,
}

/// One object living in the rapier world.
#[derive(Debug, Clone)]
pub(crate) struct SceneObject {
    pub spec: ObjectSpec,
    pub body: RigidBodyHandle,
    pub collider: ColliderHandle,
}

fn check_box(name: &str, half_extents: &Vec3, pos: &Vec3, rot: &Quat) -> Result<()> {
    if !half_extents.iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(SimError::input(
            "box half_extents",
            format!("object `{name}`: {half_extents:?} (expected three finite values > 0)"),
        ));
    }
    if !pos.iter().chain(rot.coords.iter()).all(|v| v.is_finite()) {
        return Err(SimError::input(
            "box pose",
            format!("object `{name}`: position {pos:?}, rotation {rot:?} (expected finite values)"),
        ));
    }
    Ok(())
}

impl World {
    pub(crate) fn insert_object(&mut self, spec: ObjectSpec) -> ObjectId {
        let pose = pose_rp(&spec.pos, &spec.rot);
        let builder = match spec.density {
            None => RigidBodyBuilder::fixed(),
            Some(_) => RigidBodyBuilder::dynamic().can_sleep(false),
        };
        let body = self.physics.bodies.insert(builder.pose(pose).build());
        let h = spec.half_extents;
        let collider = ColliderBuilder::cuboid(h.x, h.y, h.z)
            .density(spec.density.unwrap_or(0.0))
            .friction(spec.friction)
            .restitution(0.0)
            .collision_groups(CollisionGroup::Scene.interaction(true))
            .build();
        let collider = self.physics.colliders.insert_with_parent(collider, body, &mut self.physics.bodies);
        self.objects.push(SceneObject { spec, body, collider });
        ObjectId(self.objects.len() - 1)
    }

    /// Adds a fixed box (platform, chair seat, bed) with friction `default_friction`.
    pub fn add_static_box(
        &mut self,
        name: &str,
        half_extents: Vec3,
        pos: Vec3,
        rot: Quat,
    ) -> Result<ObjectId> {
        check_box(name, &half_extents, &pos, &rot)?;
        Ok(self.insert_object(ObjectSpec {
            name: name.to_string(),
            half_extents,
            density: None,
            pos,
            rot,
            friction: self.cfg.default_friction,
        }))
    }

    /// Adds a free box of the given density (kg/m³) with friction `default_friction`.
    pub fn add_dynamic_box(
        &mut self,
        name: &str,
        half_extents: Vec3,
        density: f32,
        pos: Vec3,
        rot: Quat,
    ) -> Result<ObjectId> {
        check_box(name, &half_extents, &pos, &rot)?;
        if !(density.is_finite() && density > 0.0) {
            return Err(SimError::input(
                "box density",
                format!("object `{name}`: {density} kg/m³ (expected a finite value > 0)"),
            ));
        }
        Ok(self.insert_object(ObjectSpec {
            name: name.to_string(),
            half_extents,
            density: Some(density),
            pos,
            rot,
            friction: self.cfg.default_friction,
        }))
    }

    pub(super) fn object(&self, id: ObjectId) -> Result<&SceneObject> {
        self.objects.get(id.0).ok_or_else(|| {
            SimError::input("ObjectId", format!("{} (this world has {} objects)", id.0, self.objects.len()))
        })
    }

    /// Number of scene objects.
    pub fn num_objects(&self) -> usize {
        self.objects.len()
    }

    /// The name an object was created with.
    pub fn object_name(&self, id: ObjectId) -> Result<&str> {
        Ok(&self.object(id)?.spec.name)
    }

    /// Whether an object is a dynamic box (one that can be carried) rather than a fixed one.
    pub fn object_is_dynamic(&self, id: ObjectId) -> Result<bool> {
        Ok(self.object(id)?.spec.density.is_some())
    }

    /// Half extents of a box object.
    pub fn object_half_extents(&self, id: ObjectId) -> Result<Vec3> {
        Ok(self.object(id)?.spec.half_extents)
    }

    /// Moves an object (static objects ignore the velocities).
    pub fn set_object_pose(
        &mut self,
        id: ObjectId,
        pos: Vec3,
        rot: Quat,
        lin_vel: Vec3,
        ang_vel: Vec3,
    ) -> Result<()> {
        let o = self.object(id)?.clone();
        check_box(&o.spec.name, &o.spec.half_extents, &pos, &rot)?;
        if !lin_vel.iter().chain(ang_vel.iter()).all(|v| v.is_finite()) {
            return Err(SimError::input(
                "object velocity",
                format!("object `{}`: {lin_vel:?}, {ang_vel:?} (expected finite values)", o.spec.name),
            ));
        }
        let rb = &mut self.physics.bodies[o.body];
        rb.set_position(pose_rp(&pos, &rot), true);
        if rb.is_dynamic() {
            rb.set_linvel(vec_rp(&lin_vel), true);
            rb.set_angvel(vec_rp(&ang_vel), true);
        }
        Ok(())
    }

    /// Resizes an object's box (per-episode size randomization); a dynamic box keeps its
    /// density, so its mass follows the new volume.
    pub fn set_object_half_extents(&mut self, id: ObjectId, half_extents: Vec3) -> Result<()> {
        let o = self.object(id)?.clone();
        if !half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
            return Err(SimError::input(
                "object half extents",
                format!("object `{}`: {half_extents:?} (expected finite values > 0)", o.spec.name),
            ));
        }
        let shape = rapier3d::geometry::SharedShape::cuboid(half_extents.x, half_extents.y, half_extents.z);
        self.physics.colliders[o.collider].set_shape(shape);
        self.objects[id.0].spec.half_extents = half_extents;
        Ok(())
    }

    /// Sets a dynamic box's density (kg/m³; per-episode mass randomization) and its mass with
    /// it. An error for a static object or a bad value.
    pub fn set_object_density(&mut self, id: ObjectId, density: f32) -> Result<()> {
        let o = self.object(id)?.clone();
        if o.spec.density.is_none() {
            return Err(SimError::input(
                "object density",
                format!("object `{}` is static: only a dynamic box has a density", o.spec.name),
            ));
        }
        if !(density.is_finite() && density > 0.0) {
            return Err(SimError::input(
                "object density",
                format!("object `{}`: {density} kg/m³ (expected a finite value > 0)", o.spec.name),
            ));
        }
        self.physics.colliders[o.collider].set_density(density);
        self.physics.bodies[o.body].recompute_mass_properties_from_colliders(&self.physics.colliders);
        self.objects[id.0].spec.density = Some(density);
        Ok(())
    }

    /// The mass of an object's body (kg; 0 for a static object).
    pub fn object_mass(&self, id: ObjectId) -> Result<f32> {
        let o = self.object(id)?;
        Ok(self.physics.bodies[o.body].mass())
    }

    /// Sets an object's friction coefficient (box/platform material randomization).
    pub fn set_object_friction(&mut self, id: ObjectId, friction: f32) -> Result<()> {
        let o = self.object(id)?.clone();
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(SimError::input(
                "object friction",
                format!("object `{}`: {friction} (expected a finite value ≥ 0)", o.spec.name),
            ));
        }
        self.physics.colliders[o.collider].set_friction(friction);
        self.objects[id.0].spec.friction = friction;
        Ok(())
    }

    /// Shows or hides an object; a hidden object neither moves nor collides.
    pub fn set_object_enabled(&mut self, id: ObjectId, enabled: bool) -> Result<()> {
        let o = self.object(id)?.clone();
        self.physics.bodies[o.body].set_enabled(enabled);
        self.physics.colliders[o.collider].set_enabled(enabled);
        Ok(())
    }

    /// Pose and velocity of an object.
    pub fn object_state(&self, id: ObjectId) -> Result<ObjectState> {
        let o = self.object(id)?;
        let rb = &self.physics.bodies[o.body];
        let (pos, rot) = pose_na(rb.position());
        Ok(ObjectState {
            pos,
            rot,
            lin_vel: vec_na(rb.linvel()),
            ang_vel: vec_na(rb.angvel()),
            enabled: rb.is_enabled(),
        })
    }

    /// Iterates over the objects as (id, name, half extents, collider) for internal readers.
    pub(crate) fn objects_iter(&self) -> impl Iterator<Item = (ObjectId, &SceneObject)> {
        self.objects.iter().enumerate().map(|(i, o)| (ObjectId(i), o))
    }
}
