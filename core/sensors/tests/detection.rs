//! AprilTag detection with pose on rendered frames, for both backends: tags at 0.5–3 m and
//! turned up to 60° away from the camera, with the renderer's default noise.
//!
//! Bounds (stated in docs/perception.md), for a 0.16 m tag on the D455 model (fx ≈ 343 px):
//! detection within the envelope 0.5–1 m up to 60°, 2 m up to 45°, 3 m up to 30° (beyond it the
//! tag is under ~10 px wide and both libraries miss it); position error at most 1.5 % of the
//! distance plus 5 mm; rotation error at most 8° for frontal views (the planar-pose ambiguity)
//! and 3° at 30°–60°; corners within 1 px of the projected truth in the frontal 1 m view.

use nalgebra::{UnitQuaternion, Vector3};
use physhsi_perception::camera::{PinholeCamera, link_to_optical};
use physhsi_perception::detect::{DetectorBackend, GrayImage, TagDetection, TagDetector};
use physhsi_perception::se3::{Pose, pose_from, position_error, relative, rotation_error};
use physhsi_perception::tag::TagLayout;
use physhsi_sensors::render::{RenderOptions, Renderer};
use physhsi_sensors::scene::{Scene, SceneBox, TagPlacement};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const TAG_SIZE: f32 = 0.16;
const TAG_ID: u32 = 42;

fn camera_world() -> Pose {
    pose_from(Vector3::new(0.0, 0.0, 1.2), link_to_optical())
}

/// A frame of a tagged box face straight ahead at `distance`, turned `angle_deg` about the
/// vertical axis, and the true `T_c^tag`.
fn frame(distance: f32, angle_deg: f32, seed: u64) -> (GrayImage, Pose, TagLayout) {
    let half = Vector3::new(0.15, 0.2, 0.2);
    let tag = TagLayout::new(TAG_ID, TAG_SIZE).unwrap();
    let tag_in_box = SceneBox::front_face_tag(&half);
    let rot =
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::PI + angle_deg.to_radians());
    let centre = Vector3::new(distance, 0.0, 1.2);
    let box_pose = pose_from(centre - rot * tag_in_box.translation.vector, rot);
    let scene = Scene::tagged_box_on_ground(190, 100, box_pose, half, TagPlacement { tag, tag_in_box })
        .validated()
        .unwrap();
    let renderer = Renderer::new(PinholeCamera::d455(), RenderOptions::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let image = renderer.render(&scene, &camera_world(), &mut rng).unwrap();
    (image, relative(&camera_world(), &(box_pose * tag_in_box)), tag)
}

fn detect(backend: DetectorBackend, image: &GrayImage) -> Vec<TagDetection> {
    let mut d = TagDetector::new(backend, PinholeCamera::d455(), TAG_SIZE).unwrap();
    d.detect(image).unwrap()
}

#[test]
fn both_backends_find_the_tag_with_accurate_corners_in_the_right_order() {
    let (image, truth, tag) = frame(1.0, 0.0, 1);
    let camera = PinholeCamera::d455();
    let expected = tag.corners_in(&truth).map(|c| camera.project(&c).unwrap());
    for backend in [DetectorBackend::Kornia, DetectorBackend::AprilTagC] {
        let found = detect(backend, &image);
        assert_eq!(found.len(), 1, "{backend:?}: {found:?}");
        let d = &found[0];
        assert_eq!((d.id, d.hamming), (TAG_ID, 0), "{backend:?}");
        for (got, want) in d.corners.iter().zip(&expected) {
            assert!((got - want).norm() < 1.0, "{backend:?}: corner {got:?} vs {want:?}");
        }
        assert!(position_error(&d.tag_in_camera, &truth) < 0.01, "{backend:?}");
        let rot = rotation_error(&d.tag_in_camera, &truth).to_degrees();
        // Frontal views are the worst case for rotation (the planar-pose ambiguity).
        assert!(rot < 5.0, "{backend:?}: rotation error {rot}°");
    }
}

#[test]
fn pose_error_is_bounded_from_half_a_metre_to_three_metres_and_up_to_60_degrees() {
    // The largest view angle each distance is required to detect at (see the module docs).
    let envelope = |distance: f32| match distance {
        d if d <= 1.0 => 60.0,
        d if d <= 2.0 => 45.0,
        _ => 30.0,
    };
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for (i, &distance) in [0.5f32, 1.0, 2.0, 3.0].iter().enumerate() {
        for (j, &angle) in [0.0f32, 30.0, 45.0, 60.0].iter().enumerate() {
            let (image, truth, _) = frame(distance, angle, (10 * i + j) as u64);
            for backend in [DetectorBackend::Kornia, DetectorBackend::AprilTagC] {
                let found = detect(backend, &image);
                let d = found.iter().find(|d| d.id == TAG_ID);
                let Some(d) = d else {
                    report.push(format!("{backend:?} {distance} m {angle}°: missed"));
                    if angle <= envelope(distance) {
                        failures.push(report.last().cloned().unwrap_or_default());
                    }
                    continue;
                };
                let pos = position_error(&d.tag_in_camera, &truth);
                let rot = rotation_error(&d.tag_in_camera, &truth).to_degrees();
                report.push(format!("{backend:?} {distance} m {angle}°: {:.1} mm {rot:.2}°", pos * 1e3));
                let rot_bound = if angle == 0.0 { 8.0 } else { 3.0 };
                if pos > 0.015 * distance + 0.005 || rot > rot_bound {
                    failures.push(report.last().cloned().unwrap_or_default());
                }
            }
        }
    }
    eprintln!("{}", report.join("\n"));
    assert!(failures.is_empty(), "outside the bounds: {failures:?}");
}

#[test]
fn bad_images_give_clear_errors() {
    assert!(GrayImage::new(0, 480, vec![]).unwrap_err().to_string().contains("no pixels"));
    let err = GrayImage::new(640, 480, vec![0; 10]).unwrap_err().to_string();
    assert!(err.contains("307200") && err.contains("10"), "{err}");
    let small = GrayImage::new(320, 240, vec![128; 320 * 240]).unwrap();
    for backend in [DetectorBackend::Kornia, DetectorBackend::AprilTagC] {
        let mut d = TagDetector::new(backend, PinholeCamera::d455(), TAG_SIZE).unwrap();
        let err = d.detect(&small).unwrap_err().to_string();
        assert!(err.contains("320×240") && err.contains("640×480"), "{err}");
        // A uniform image of the right size holds no tag.
        let blank = GrayImage::new(640, 480, vec![128; 640 * 480]).unwrap();
        assert!(d.detect(&blank).unwrap().is_empty());
    }
    assert!(TagDetector::new(DetectorBackend::Kornia, PinholeCamera::d455(), -0.1).is_err());
}

#[test]
fn rendering_is_deterministic_per_seed_and_the_noise_depends_on_it() {
    let (a, _, _) = frame(1.5, 20.0, 7);
    let (b, _, _) = frame(1.5, 20.0, 7);
    let (c, _, _) = frame(1.5, 20.0, 8);
    assert_eq!(a, b);
    assert_ne!(a, c);
    let differing = a.pixels().iter().zip(c.pixels()).filter(|(x, y)| x != y).count();
    assert!(differing > 640 * 480 / 4, "noise should touch most pixels: {differing}");
}
