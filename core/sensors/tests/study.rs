//! The localization study end to end: a small run in the normal test suite, the full 50-trial
//! run behind `#[ignore]` (run it with
//! `cargo test --release -p physhsi-sensors --test study -- --ignored`; 3.5 min in the dev profile).

use physhsi_sensors::study::{StudyConfig, run_study, summarize, write_csv, write_plot};

#[test]
fn a_few_trials_switch_from_coarse_to_fine_and_the_fine_estimate_is_better() {
    let config = StudyConfig { trials: 3, camera_hz: 5.0, ..StudyConfig::paper() };
    let results = run_study(&config, &|| {}).unwrap();
    let s = summarize(&results);
    eprintln!("{s:?}");
    assert_eq!(s.trials, 3);
    // The coarse error is the ≈ 0.3 m manual offset plus a little drift.
    assert!((0.2..0.45).contains(&s.coarse_error_m_median), "{s:?}");
    assert!(s.acquired_fraction > 0.6, "{s:?}");
    // The whole tag enters the 40°-pitched view at ≈ 4.8 m (camera ≈ 1.2 m high, top of the
    // view 11.5° below the horizon); the switch cannot come earlier, and must come before 1.5 m.
    assert!((1.5..5.0).contains(&s.switch_distance_m_median), "{s:?}");
    assert!(s.fine_error_m_median_within_2m < 0.12, "{s:?}");
    assert!(s.fine_error_m_median_within_2m < 0.5 * s.coarse_error_m_median, "{s:?}");
    // Same seed, same results, whatever the thread count.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let again = pool.install(|| run_study(&config, &|| {}).unwrap());
    assert_eq!(results, again);

    let dir = tempfile::tempdir().unwrap();
    write_csv(dir.path(), &results).unwrap();
    write_plot(&dir.path().join("localization.png"), &results).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("samples.csv")).unwrap();
    assert!(csv.starts_with("trial,t_s,distance_m,state,error_m\n") && csv.contains(",fine,"));
    let png = std::fs::read(dir.path().join("localization.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
#[ignore = "full study, 3.5 min in the dev profile on 2 cores: cargo test -p physhsi-sensors --test study -- --ignored"]
fn the_full_study_reproduces_the_papers_qualitative_result() {
    let results = run_study(&StudyConfig::paper(), &|| {}).unwrap();
    let s = summarize(&results);
    eprintln!("{}", serde_json::to_string_pretty(&s).unwrap());
    assert_eq!(s.trials, 50);
    assert!(s.acquired_fraction >= 0.8, "{s:?}");
    assert!(s.fine_error_m_median_within_2m < 0.1, "{s:?}");
    assert!(s.coarse_error_m_median > 0.2, "{s:?}");
}
