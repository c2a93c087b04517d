//! Recording simulated worlds to MCAP for Foxglove: link frames as `foxglove.FrameTransforms`,
//! the robot's collision boxes and the scene objects as `foxglove.SceneUpdate` primitives.
//!
//! One mechanism serves every recording of a world: motion replays, training and evaluation
//! runs (`--record`). Each env is its own subtree (`env<k>/…`) under the `world` frame so several
//! envs can share a file.

use physhsi_record::topics::{SCENE, TF, WORLD_FRAME};
use physhsi_record::{Color, Entity, Primitive, Recorder, Shape, Time, Transform};
use physhsi_sim::{Link, ShapeKind, World};

fn iso(pos: &physhsi_math::Vec3, rot: &physhsi_math::Quat) -> nalgebra::Isometry3<f32> {
    nalgebra::Isometry3::from_parts(nalgebra::Translation3::from(*pos), *rot)
}

/// The frame name of a link of env `env`: `env<k>/<urdf link name>`.
pub fn link_frame(env: usize, link: Link) -> String {
    format!("env{env}/{}", link.urdf_name())
}

/// Writes the state of `world` (env index `env`) at `time`.
pub fn log_world(rec: &mut Recorder, time: Time, env: usize, world: &World) -> physhsi_record::Result<()> {
    let transforms: Vec<Transform> = Link::ALL
        .iter()
        .map(|&link| {
            let (p, q) = world.link_pose(link);
            Transform::new(WORLD_FRAME, link_frame(env, link), &iso(&p, &q))
        })
        .collect();
    rec.frame_transforms(TF, time, &transforms)?;
    let entities: Vec<Entity> = world
        .collision_shapes()
        .into_iter()
        .filter(|s| s.enabled)
        .map(|s| {
            let (shape, color) = match s.kind {
                ShapeKind::Box { half_extents } => {
                    let color = if s.name.starts_with("robot/") { Color::GREY } else { Color::BROWN };
                    (Shape::Box { size: half_extents * 2.0 }, color)
                }
                ShapeKind::Plane => (
                    Shape::Box { size: physhsi_math::Vec3::new(20.0, 20.0, 0.001) },
                    Color::rgba(0.3, 0.3, 0.3, 0.4),
                ),
                ShapeKind::Terrain { half_size, relief } => (
                    Shape::Box {
                        size: physhsi_math::Vec3::new(2.0 * half_size, 2.0 * half_size, relief.max(0.001)),
                    },
                    Color::rgba(0.45, 0.35, 0.25, 0.35),
                ),
            };
            Entity::new(format!("env{env}/{}", s.name), WORLD_FRAME).with(Primitive::new(
                shape,
                iso(&s.pos, &s.rot),
                color,
            ))
        })
        .collect();
    rec.scene_snapshot(&format!("{SCENE}/env{env}"), time, &entities)
}
