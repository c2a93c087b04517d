//! The mirror tool against the G1 itself: a mirrored released clip, put through the URDF's
//! forward kinematics, places each hand and foot where the reflection of its partner's was. This
//! checks the joint-naming rule of `tools::mirror` (roll and yaw joints change sign, pitch-axis
//! joints keep it) and the URDF's left–right symmetry together; a wrong sign for any joint of a
//! chain moves its end link by centimetres.

use physhsi_core::motion::library::load_clip_file;
use physhsi_core::motion::tools::mirror::mirror_clip;
use physhsi_core::sim::{G1Model, JointArray, Link, ModelOptions, NUM_JOINTS};
use physhsi_math::Vec3;

fn pose(q: &[f32]) -> JointArray {
    let mut a = [0.0; NUM_JOINTS];
    a.copy_from_slice(q);
    a
}

#[test]
fn a_mirrored_clip_puts_each_end_link_at_its_partners_reflection() {
    let Some(assets) =
        physhsi_assets::for_test("a_mirrored_clip_puts_each_end_link_at_its_partners_reflection")
    else {
        return;
    };
    let model = G1Model::load(&assets, &ModelOptions::default()).unwrap();
    let file = assets.dataset_dir().join("dataset_styleloco/HighKnees_SW.pt");
    let clip = load_clip_file(&file, Some("loco"), None).unwrap();
    let mirrored = mirror_clip(&clip).unwrap();
    let reflect = |p: Vec3| Vec3::new(p.x, -p.y, p.z);
    let pairs = [
        (Link::LeftPalm, Link::RightPalm),
        (Link::LeftAnklePitch, Link::RightAnklePitch),
        (Link::LeftAnkleRoll, Link::RightAnkleRoll),
    ];
    let mut worst = 0.0f32;
    for i in (0..clip.frames()).step_by(7) {
        let (q, qm) = (pose(clip.joint_pos_at(i)), pose(mirrored.joint_pos_at(i)));
        for (left, right) in pairs {
            for (a, b) in [(left, right), (right, left)] {
                let want = reflect(model.link_pose_in_pelvis(b, &q).0);
                let got = model.link_pose_in_pelvis(a, &qm).0;
                worst = worst.max((got - want).norm());
            }
        }
    }
    // The URDF's partners differ by ≤ 10 µm in their origins.
    assert!(worst < 1e-3, "an end link is {worst} m from its partner's reflection");
    // The clip really is asymmetric (a sidestep), so the check has something to catch.
    let (q, qm) = (pose(clip.joint_pos_at(30)), pose(mirrored.joint_pos_at(30)));
    let moved = (model.link_pose_in_pelvis(Link::LeftPalm, &q).0
        - model.link_pose_in_pelvis(Link::LeftPalm, &qm).0)
        .norm();
    assert!(moved > 0.01, "the left palm moved only {moved} m under mirroring");
}
