//! L2 against the all-orders path tracer on three of the media its scales were fitted
//! on (`lumivol_core::media`; none is a study scene): a guard that the fitted model keeps
//! the accuracy `docs/fit_ms.txt` records, with the truth's own noise taken out.

use lumivol_core::compare::noise_free_rel_rmse;
use lumivol_core::march::{Method, render};
use lumivol_core::media::{MsShape, ms_medium};
use lumivol_core::path::{PathSettings, render_path};
use lumivol_core::prepared::PreparedScene;

#[test]
fn l2_tracks_all_orders_of_scattering_where_l1_cannot() {
    // Measured at 256 spp, 40×40 (docs/fit_ms.txt, twenty-first session): L2 8.2 %,
    // 10.0 %, 10.4 % (twentieth session: 8.2, 9.7, 10.4; fourth: 8.8, 9.9, 10.4). The
    // issue's targets: ≤ 15 %; at most half of L1's error where the higher orders carry
    // much of the light (the balls: L1 58–70 % from all orders); never above L1's (the
    // blob, whose surfaces reflect mostly once: L1 18 % in docs/fit_ms.txt).
    let media = [
        (MsShape::Ball, 0.8, 0.3, 1.0, 0.5),
        (MsShape::Blob, 0.8, 0.0, 0.0, 1.0),
        (MsShape::LargeBall, 0.95, 0.3, 1.0, 0.5),
    ];
    for (shape, albedo, g, beta, of_l1) in media {
        let scene = ms_medium(shape, albedo, g, beta);
        let prepared = PreparedScene::new(&scene);
        let (w, h) = (32, 32);
        let truth = render_path(
            &prepared,
            PathSettings {
                spp: 96,
                max_depth: 0,
            },
            w,
            h,
            &|_| {},
        );
        let err = |m| {
            let img = render(&prepared, m, w, h, &|_| {});
            noise_free_rel_rmse(&img, &truth.mean, &truth.std_err, true).unwrap()
        };
        let (l1, l2) = (err(Method::L1), err(Method::L2));
        println!(
            "{} a={albedo}: L1 {:.1} %, L2 {:.1} %",
            shape.name(),
            100.0 * l1,
            100.0 * l2
        );
        assert!(l2 <= 0.15, "{}: L2 {l2}", shape.name());
        assert!(
            l2 <= of_l1 * l1,
            "{}: L2 {l2} against L1 {l1}",
            shape.name()
        );
    }
}
