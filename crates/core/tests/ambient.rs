//! The interactive ambient against the path tracer's environment: fitting media
//! (`lumivol_core::media`, none a study scene) lit by the environment alone, L1 against
//! single scattering. Forward-scattering matter sends the eye the environment behind it
//! (`source::seen_occlusion`); the plain mean over directions made it up to 2.6× too
//! bright. Surfaces keep the plain mean, and stay darker than the truth.

use lumivol_core::compare::noise_free_rel_rmse;
use lumivol_core::march::{Method, render};
use lumivol_core::media::{MsShape, ms_medium};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;

/// L1 on a fitting medium lit by a unit environment alone, against the single-scattering
/// path tracer (32×32, 96 spp): relRMSE with the truth's noise taken out, and the
/// summed radiance over the truth's.
fn l1_under_the_environment(shape: MsShape, albedo: f32, g: f32, beta: f32) -> (f64, f64) {
    let mut scene = ms_medium(shape, albedo, g, beta);
    scene.light.irradiance = [0.0; 3];
    scene.light.ambient = [1.0; 3];
    let prepared = PreparedScene::new(&scene);
    let (w, h) = (32, 32);
    let ps = PathSettings {
        spp: 96,
        max_depth: 1,
    };
    let truth = render_path(&prepared, ps, w, h, &|_| {});
    let img = render(&prepared, Method::L1, w, h, &|_| {});
    let err = noise_free_rel_rmse(&img, &truth.mean, &truth.std_err, true).unwrap();
    let sum = |im: &lumivol_core::Image| im.pixels.iter().map(|p| p[0] as f64).sum::<f64>();
    let ratio = sum(&img) / sum(&truth.mean);
    println!(
        "{} a={albedo} g={g} β={beta}: L1 {:.1} %, brightness {ratio:.3}",
        shape.name(),
        100.0 * err
    );
    (err, ratio)
}

#[test]
fn l1_ambient_matches_single_scattering_of_the_environment() {
    // (shape, albedo, g, β, relRMSE bound). Measured (noise taken out): 22.9, 19.9,
    // 3.8, 4.0 %, brightness 1.04–1.06; with the plain mean over directions (the
    // estimate before) the first was 124 % and 2.57× too bright.
    let media = [
        (MsShape::Ball, 0.8, 0.7, 1.0, 0.30),
        (MsShape::NoiseBall, 0.5, 0.7, 1.0, 0.30),
        (MsShape::Ball, 0.8, 0.3, 1.0, 0.20),
        (MsShape::Ball, 0.8, 0.0, 1.0, 0.20),
    ];
    for (shape, albedo, g, beta, bound) in media {
        let (err, ratio) = l1_under_the_environment(shape, albedo, g, beta);
        assert!(err <= bound, "{} g={g}: L1 {err}", shape.name());
        assert!(
            (0.9..=1.12).contains(&ratio),
            "{} g={g}: brightness {ratio}",
            shape.name()
        );
    }
}

#[test]
fn surface_ambient_keeps_the_plain_mean() {
    // The opaque blob with β = 0 (surfaces): the surface share's plain mean gives 0.73
    // of the truth's radiance (32.3 % relRMSE), the open hemisphere's `O + 2b·n` gave
    // 1.53 at 40×40, 256 spp (docs/method.md). The bounds say what docs/method.md
    // claims: darker than the truth, not by half.
    let (_, ratio) = l1_under_the_environment(MsShape::Blob, 0.8, 0.0, 0.0);
    assert!((0.6..0.85).contains(&ratio), "brightness {ratio}");
}
