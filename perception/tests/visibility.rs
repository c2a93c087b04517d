//! The visibility test against the mask rules of spec §2.5, one condition at a time.

use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};
use physhsi_perception::camera::link_to_optical;
use physhsi_perception::se3::{Pose, pose_from};
use physhsi_perception::tag::TagLayout;
use physhsi_perception::visibility::{Visibility, VisibilityParams, tag_visibility};

/// Camera at the world origin looking along +x (camera link = world axes).
fn camera() -> Pose {
    pose_from(Vector3::zeros(), link_to_optical())
}

/// A 0.1 m tag at `centre` whose face points along −x (towards the camera), turned by `yaw`
/// about the world z axis.
fn corners(centre: Vector3<f32>, yaw_deg: f32) -> [Point3<f32>; 4] {
    let facing_minus_x = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        Vector3::new(0.0, -1.0, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(-1.0, 0.0, 0.0),
    ]));
    let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians());
    let rot = yaw * UnitQuaternion::from_rotation_matrix(&facing_minus_x);
    TagLayout::new(0, 0.1).unwrap().corners_in(&pose_from(centre, rot))
}

fn check(centre: [f32; 3], yaw: f32) -> Visibility {
    let params = VisibilityParams::paper().validated().unwrap();
    tag_visibility(&camera(), &corners(Vector3::from(centre), yaw), &params)
}

fn expect(v: Visibility, facing: bool, in_fov: bool, in_range: bool) {
    assert_eq!(v, Visibility { facing, in_fov, in_range });
    assert_eq!(v.visible(), facing && in_fov && in_range);
}

#[test]
fn tag_straight_ahead_within_range_is_visible() {
    expect(check([1.5, 0.0, 0.0], 0.0), true, true, true);
}

#[test]
fn distance_condition_uses_2_5_m_to_the_tag_centre() {
    expect(check([2.45, 0.0, 0.0], 0.0), true, true, true);
    expect(check([2.55, 0.0, 0.0], 0.0), true, true, false);
}

#[test]
fn facing_condition_is_the_angle_between_normal_and_camera_direction() {
    // c_f = cos 60°: 55° off the normal passes, 65° fails, a tag turned away fails.
    expect(check([1.5, 0.0, 0.0], 55.0), true, true, true);
    expect(check([1.5, 0.0, 0.0], 65.0), false, true, true);
    assert!(!check([1.5, 0.0, 0.0], 180.0).facing);
}

#[test]
fn every_corner_must_be_inside_the_horizontal_and_vertical_fov() {
    // hfov/2 = 43°: corners at y = 0.75…0.85 (36.9°–40.4°) pass; 0.90…1.00 (42°–45°) fail.
    expect(check([1.0, 0.8, 0.0], 0.0), true, true, true);
    expect(check([1.0, 0.95, 0.0], 0.0), true, false, true);
    // vfov/2 = 28.5°: corners at z = −0.55…−0.65 (28.8°–33°) fail, −0.35…−0.45 pass.
    expect(check([1.0, 0.0, -0.6], 0.0), true, false, true);
    expect(check([1.0, 0.0, -0.4], 0.0), true, true, true);
}

#[test]
fn corners_behind_or_too_close_to_the_camera_fail_the_fov_condition() {
    // Behind the camera, facing it.
    let params = VisibilityParams::paper();
    let behind = corners(Vector3::new(-1.5, 0.0, 0.0), 180.0);
    let v = tag_visibility(&camera(), &behind, &params);
    assert!(v.facing && !v.in_fov, "{v:?}");
    // 0.09 m ahead: inside the angles but closer than the 0.1 m minimum depth.
    let tiny = TagLayout::new(0, 0.01).unwrap();
    let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f32::consts::FRAC_PI_2);
    let near = tiny.corners_in(&pose_from(Vector3::new(0.09, 0.0, 0.0), rot));
    let v = tag_visibility(&camera(), &near, &params);
    assert!(v.facing && !v.in_fov && v.in_range, "{v:?}");
    let ok = tiny.corners_in(&pose_from(Vector3::new(0.2, 0.0, 0.0), rot));
    assert!(tag_visibility(&camera(), &ok, &params).visible());
}

#[test]
fn invalid_thresholds_are_rejected() {
    let mut p = VisibilityParams::paper();
    p.facing_cos = 1.5;
    assert!(p.validated().unwrap_err().to_string().contains("facing_cos"));
    let mut p = VisibilityParams::paper();
    p.hfov = f32::NAN;
    assert!(p.validated().is_err());
    let mut p = VisibilityParams::paper();
    p.max_distance = -1.0;
    assert!(p.validated().is_err());
}
