//! Optional config keys (`Option` fields, unset written as `"none"`): they appear in the
//! effective configuration of both profiles, and a config layer may set them and unset them
//! (before, a key unset by default was absent from the defaults and refused as unknown).

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::run::RunSettings;
use physhsi_fixture_task::FixtureStand;

fn settings(profile: Profile, sets: &[&str]) -> Result<RunSettings, String> {
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    RunSettings::build(&FixtureStand, profile, None, &sets).map_err(|e| e.to_string())
}

#[test]
fn an_optional_key_unset_by_default_can_be_set_and_a_set_one_unset() {
    // The paper leaves the discriminator's later-layer init unset; the release sets it to 1.0.
    let paper = settings(Profile::Paper, &[]).unwrap();
    assert_eq!(paper.learn.amp.later_layer_init, None);
    assert!(paper.to_toml().contains("later_layer_init = \"none\""), "printed as unset");
    let set = settings(Profile::Paper, &["learn.amp.later_layer_init=1.0"]).unwrap();
    assert_eq!(set.learn.amp.later_layer_init, Some(1.0));
    let unset = settings(Profile::Official, &["learn.amp.later_layer_init=\"none\""]).unwrap();
    assert_eq!(unset.learn.amp.later_layer_init, None);
    let unclipped = settings(Profile::Paper, &["learn.ppo.value_clip=\"none\""]).unwrap();
    assert_eq!(unclipped.learn.ppo.value_clip, None);
    // A string other than "none" is still refused, naming the key.
    let err = settings(Profile::Paper, &["learn.ppo.value_clip=\"off\""]).err().unwrap();
    assert!(err.contains("learn.ppo.value_clip") && err.contains("expected float"), "{err}");
}
