//! Gradients of the windowed value and the "surfaceness" derived from them.

use glam::Vec3;

use crate::prepared::PreparedVolume;

/// Central differences of `s` in index space at index coordinates `p`, one voxel apart
/// (units: per voxel). Twin of `gradient_index` in `shaders/common/gradient.wgsl`.
#[inline]
pub fn gradient_index(vol: &PreparedVolume, p: Vec3) -> Vec3 {
    let d = |e: Vec3| vol.sample_s(p + e) - vol.sample_s(p - e);
    0.5 * Vec3::new(d(Vec3::X), d(Vec3::Y), d(Vec3::Z))
}

/// The world-space gradient of `s` (per mm) at index coordinates `p`.
#[inline]
pub fn gradient_world(vol: &PreparedVolume, p: Vec3) -> Vec3 {
    vol.gradient_to_world * gradient_index(vol, p)
}

/// How surface-like a sample is, from its gradient magnitude (per mm):
/// `m = 1 − exp(−(|∇s|/G)³)`, 0 in homogeneous matter, → 1 at sharp boundaries.
#[inline]
pub fn surfaceness(gradient_magnitude: f32, surface_gradient: f32) -> f32 {
    let x = gradient_magnitude / surface_gradient;
    1.0 - (-(x * x * x)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Scene, SceneVolume};
    use crate::transfer::TransferFunction;
    use crate::volume::{VolumeData, Voxels};
    use glam::Mat4;
    use std::sync::Arc;

    fn scene_with(affine: Mat4, f: impl Fn(Vec3) -> f32) -> Scene {
        let n = 16u32;
        let mut v = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    v.push(f(
                        affine.transform_point3(Vec3::new(i as f32, j as f32, k as f32))
                    ));
                }
            }
        }
        let data = VolumeData::new("f", [n; 3], Voxels::F32(v), affine).unwrap();
        let mut sv = SceneVolume::new(Arc::new(data), TransferFunction::preset("opaque").unwrap());
        sv.window = [-1000.0, 1000.0];
        Scene::with_auto_camera(vec![sv])
    }

    #[test]
    fn world_gradient_of_a_linear_field_under_a_sheared_flipped_affine() {
        let affine = Mat4::from_cols_array_2d(&[
            [-1.5, 0.0, 0.0, 0.0],
            [0.3, 0.8, 0.0, 0.0],
            [0.0, 0.2, 2.0, 0.0],
            [5.0, -3.0, 7.0, 1.0],
        ]);
        let a = Vec3::new(3.0, -2.0, 0.5);
        let scene = scene_with(affine, |x| a.dot(x));
        let prep = crate::prepared::PreparedScene::new(&scene);
        let g = gradient_world(&prep.volumes[0], Vec3::new(7.3, 8.1, 6.6));
        // s = (a·x + 1000)/2000, so ∇s = a/2000 per mm.
        let expect = a / 2000.0;
        assert!((g - expect).length() < 1e-6, "{g} vs {expect}");
    }

    #[test]
    fn gradient_of_a_quadratic_is_exact_at_voxel_centres() {
        // Central differences are exact for quadratics at grid points.
        let scene = scene_with(Mat4::from_scale(Vec3::splat(0.5)), |x| x.length_squared());
        let prep = crate::prepared::PreparedScene::new(&scene);
        let p = Vec3::new(6.0, 7.0, 8.0);
        let x = p * 0.5;
        let g = gradient_world(&prep.volumes[0], p);
        let expect = 2.0 * x / 2000.0;
        assert!((g - expect).length() < 1e-6, "{g} vs {expect}");
    }

    #[test]
    fn surfaceness_is_monotone_in_unit_range() {
        let mut last = -1.0;
        for i in 0..100 {
            let m = surfaceness(i as f32 * 0.01, 0.1);
            assert!((0.0..=1.0).contains(&m) && m >= last);
            last = m;
        }
        assert_eq!(surfaceness(0.0, 0.1), 0.0);
        assert!(surfaceness(1.0, 0.1) > 0.999);
    }
}
