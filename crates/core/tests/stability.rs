//! Numerical stability where methods fail: random scenes (property tests) and named
//! edge cases. Every image must be finite, alpha in [0, 1], radiance under the bound
//! derived from the light and albedo (no energy created by L2's scatter weights).

#[path = "../../../tests/support/random_scene.rs"]
mod random_scene;

use lumivol_core::march::{Method, render};
use lumivol_core::prepared::PreparedScene;
use lumivol_core::{Image, Scene};
use proptest::prelude::*;
use random_scene::{build, radiance_bound, scene_spec};

fn check(scene: &Scene, img: &Image, what: &str) -> Result<(), TestCaseError> {
    let bound = radiance_bound(scene);
    for (i, p) in img.pixels.iter().enumerate() {
        prop_assert!(
            p.iter().all(|v| v.is_finite()),
            "{what}: pixel {i} not finite: {p:?}"
        );
        prop_assert!(
            (0.0..=1.0).contains(&p[3]),
            "{what}: pixel {i} alpha {}",
            p[3]
        );
        prop_assert!(
            p[..3].iter().all(|v| *v >= 0.0 && *v <= bound),
            "{what}: pixel {i} {p:?} over bound {bound}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_scenes_render_finite_bounded_images(spec in scene_spec()) {
        let scene = build(&spec);
        let prepared = PreparedScene::new(&scene);
        for m in Method::ALL {
            let img = render(&prepared, m, 16, 12, &|_| {});
            check(&scene, &img, m.name())?;
        }
    }
}

/// The generator makes scenes that are seen: most random cameras see some matter, so
/// the property above is not passing on empty images.
#[test]
fn random_scenes_are_mostly_visible() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut seen, n) = (0, 40);
    for _ in 0..n {
        let scene = build(&scene_spec().new_tree(&mut runner).unwrap().current());
        let img = render(&PreparedScene::new(&scene), Method::L1, 12, 9, &|_| {});
        if img.pixels.iter().any(|p| p[3] > 0.01) {
            seen += 1;
        }
    }
    println!("{seen} of {n} random scenes have visible matter");
    assert!(seen * 2 > n, "{seen} of {n}");
}
