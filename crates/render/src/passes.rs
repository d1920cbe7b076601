//! How many dispatches a frame takes. llvmpipe (Mesa's lavapipe) ends every loop of a
//! shader invocation once their iterations together pass 65535, silently; a ray through
//! translucent matter at fine steps needs more (each primary sample's shadow ray is a
//! loop of its own). So on such a driver a frame is several dispatches, each taking a
//! bounded number of primary samples per ray and storing the ray's state for the next.
//! Other drivers have no such limit and take one dispatch.

use lumivol_core::Method;
use lumivol_core::march::{ENTRY_MAX_BISECTIONS, THICK_STEP_CELLS};
use lumivol_core::settings::MAX_SCATTER_SAMPLES;
use lumivol_core::shadow::{AO_DIRECTIONS, AO_MAX_SEGMENTS, AO_SERIES_COUNT, SHADOW_START_TAU};

/// llvmpipe's budget of loop iterations per invocation (gallivm's
/// `LP_MAX_TGSI_LOOP_ITERATIONS`), less a margin for the loops outside the march.
pub const LOOP_BUDGET: u64 = 65_535 - 1_024;

/// The most dispatches one frame may take; a frame that needs more is refused.
pub const MAX_PASSES: u32 = 1024;

/// What bounds a ray's loop iterations: the scene's size and steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarchBounds {
    /// Diagonal of the visible volumes' world box, mm: no ray is longer inside it.
    pub diagonal_mm: f32,
    /// The longest chord of that box along the light's direction, mm
    /// ([`longest_chord`]): no shadow ray is longer.
    pub shadow_reach_mm: f32,
    /// Primary step, mm.
    pub step_mm: f32,
    /// Shadow step, mm.
    pub shadow_step_mm: f32,
    /// The largest summed extinction anywhere, per mm (sets the shadow ray's fine start).
    pub sigma_max: f32,
    /// Visible volumes.
    pub volumes: usize,
    /// The most volumes one cell of the world grid lists at its points
    /// ([`lumivol_core::world_grid::WorldGrid::most_here`]): what a sample's loops visit.
    pub volumes_here: usize,
    /// The most volumes one cell lists towards the light
    /// ([`lumivol_core::world_grid::WorldGrid::most_toward_light`]): what a shadow ray's
    /// loops visit.
    pub volumes_toward_light: usize,
    /// Whether the environment lights the scene: only then do the shadowed methods
    /// march every occlusion direction, fade it and weight it per volume (L2's series
    /// march the first `AO_SERIES_COUNT` without it).
    pub ambient: bool,
}

impl MarchBounds {
    /// The most loop iterations one primary sample of `method` can take (shadow ray,
    /// ambient occlusion, the cells of a thick step, scatter samples, the sample itself
    /// and the loops over the volumes inside each of them), as the 8 lanes of a
    /// llvmpipe SIMD group run their loops together.
    pub fn iterations_per_sample(&self, method: Method) -> u64 {
        let all = self.volumes.max(1) as u64;
        // The sample's own loops visit the volumes of its cell of the world grid.
        let v = self.volumes_here.clamp(1, self.volumes.max(1)) as u64;
        let cells = THICK_STEP_CELLS as u64;
        let bisections = ENTRY_MAX_BISECTIONS as u64;
        // The sample, the cells of a step whose extinction changes, their two searches
        // (the median, a face) and a face's bisection; the cut's faces over every volume;
        // over the cell's volumes: three gathers, the cut's candidates and its two
        // extinctions, one extinction per cell and per bisection, the empty skip, and
        // the emission of each.
        let mut n = 1 + 3 * cells + bisections + all + v * (3 + 3 + cells + bisections + 2);
        if method.shadows() {
            let ds = self.shadow_step_mm as f64;
            let reach = (self.shadow_reach_mm as f64 / ds).ceil() + 1.0;
            let fine = (ds * self.sigma_max as f64 / SHADOW_START_TAU as f64)
                .max(1.0)
                .log2()
                .ceil();
            let substeps = (reach + fine).min(u32::MAX as f64) as u64;
            // Per sub-step one loop over the crossed volumes' steps and empty skips
            // and one over their bounds (llvmpipe runs the second's pass even where
            // the step does not grow); the boxes and first values once per ray.
            // The crossed volumes are among those the cell lists towards the light.
            let crossed = self.volumes_toward_light.clamp(1, self.volumes.max(1)) as u64;
            // Once per ray: the boxes, the insertion of each crossed volume in order of
            // entry (a pass for each, and up to crossed·(crossed − 1)/2 shifts in all)
            // and the first values.
            let per_ray = 2 * crossed + crossed + crossed * (crossed - 1) / 2;
            let shadow = substeps.saturating_mul(1 + 2 * crossed) + per_ray;
            // Per direction the last box exit over every volume and its segments over
            // the cell's volumes, then, with the environment on, the fade over the
            // step and each volume's weighting of the directions. With it off, the
            // code skipped at run time still costs llvmpipe a pass per loop (it runs
            // branches whose lanes are all false): the unmarched rays' four nested
            // loops, the fade's two call sites and each volume's weighting.
            let (dirs, after) = match (self.ambient, method.uses_series()) {
                (true, _) => (
                    AO_DIRECTIONS.len() as u64,
                    AO_DIRECTIONS.len() as u64 * (1 + v),
                ),
                (false, true) => (AO_SERIES_COUNT as u64, 2 + v),
                (false, false) => (0, 4 + 2 + v),
            };
            let ao = dirs * (1 + all + AO_MAX_SEGMENTS as u64 * (1 + v)) + after;
            n = n.saturating_add(shadow + ao);
        }
        if method.uses_scatter_samples() {
            n += MAX_SCATTER_SAMPLES as u64 * v;
        }
        n
    }

    /// The most primary samples a ray can take.
    pub fn primary_samples(&self) -> u64 {
        ((self.diagonal_mm / self.step_mm) as f64).ceil() as u64 + 2
    }

    /// `(samples per ray and dispatch, dispatches)` for `method` under a loop budget
    /// (`None`: no limit, one dispatch).
    pub fn passes(&self, method: Method, budget: Option<u64>) -> (u32, u32) {
        let Some(budget) = budget else {
            return (u32::MAX, 1);
        };
        let per_pass = (budget / self.iterations_per_sample(method)).max(1);
        let passes = self.primary_samples().div_ceil(per_pass);
        (
            per_pass.min(u32::MAX as u64) as u32,
            passes.min(u32::MAX as u64) as u32,
        )
    }
}

/// The longest segment along unit `dir` inside the box `[lo, hi]` (world mm): its
/// extent over `|dir|` on the axis where that is least (the diagonal's length for a
/// zero direction, which bounds every segment).
pub fn longest_chord(lo: glam::Vec3, hi: glam::Vec3, dir: glam::Vec3) -> f32 {
    let e = hi - lo;
    let along = |extent: f32, d: f32| match d.abs() > 1e-12 {
        true => extent / d.abs(),
        false => f32::INFINITY,
    };
    let chord = along(e.x, dir.x)
        .min(along(e.y, dir.y))
        .min(along(e.z, dir.z));
    chord.min(e.length())
}

/// The loop budget of the device's driver: [`LOOP_BUDGET`] on llvmpipe, none elsewhere.
pub fn loop_budget(adapter_name: &str) -> Option<u64> {
    adapter_name.contains("llvmpipe").then_some(LOOP_BUDGET)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds(step: f32, shadow: f32) -> MarchBounds {
        MarchBounds {
            diagonal_mm: 300.0,
            shadow_reach_mm: 300.0,
            step_mm: step,
            shadow_step_mm: shadow,
            sigma_max: 10.0,
            volumes: 2,
            volumes_here: 2,
            volumes_toward_light: 2,
            ambient: true,
        }
    }

    #[test]
    fn the_longest_chord_is_the_box_along_the_direction() {
        let (lo, hi) = (glam::Vec3::ZERO, glam::Vec3::new(64.0, 64.0, 4100.0));
        assert_eq!(longest_chord(lo, hi, glam::Vec3::Z), 4100.0);
        assert_eq!(longest_chord(lo, hi, glam::Vec3::X), 64.0);
        let d = glam::Vec3::new(1.0, 0.0, 1.0).normalize();
        assert!((longest_chord(lo, hi, d) - 64.0 * 2f32.sqrt()).abs() < 1e-3);
        assert_eq!(longest_chord(lo, hi, glam::Vec3::ZERO), (hi - lo).length());
    }

    /// 64 volumes side by side: a sample's loops visit its cell's few, so a frame takes
    /// far fewer dispatches than if every sample visited all 64.
    #[test]
    fn the_world_grid_bounds_the_loops_by_a_cells_volumes() {
        let mut b = bounds(0.5, 1.0);
        b.volumes = 64;
        b.volumes_here = 64;
        b.volumes_toward_light = 64;
        let all = b.iterations_per_sample(Method::L1);
        b.volumes_here = 4;
        b.volumes_toward_light = 15;
        let few = b.iterations_per_sample(Method::L1);
        assert!(few * 3 < all, "{few} against {all}");
        let (per, n) = b.passes(Method::L1, Some(LOOP_BUDGET));
        assert!(per as u64 * few <= LOOP_BUDGET && per as u64 * n as u64 >= b.primary_samples());
        // A cell never counts more than the scene holds.
        b.volumes_here = 100;
        b.volumes_toward_light = 100;
        assert_eq!(b.iterations_per_sample(Method::L1), all);
    }

    /// With the ambient off L1 marches no occlusion ray and L2 only its series' six,
    /// though the skipped loops still cost a pass each (v = 2 volumes here); Phong
    /// marches none either way.
    #[test]
    fn the_ambient_off_counts_only_the_occlusion_rays_marched() {
        let on = bounds(0.5, 1.0);
        let off = MarchBounds {
            ambient: false,
            ..on
        };
        let segments = AO_MAX_SEGMENTS as u64 * 3;
        let l1 = on.iterations_per_sample(Method::L1) - off.iterations_per_sample(Method::L1);
        assert_eq!(
            l1,
            AO_DIRECTIONS.len() as u64 * (3 + segments + 3) - (6 + 2)
        );
        let l2 = on.iterations_per_sample(Method::L2) - off.iterations_per_sample(Method::L2);
        let unmarched = (AO_DIRECTIONS.len() - AO_SERIES_COUNT) as u64;
        assert_eq!(
            l2,
            unmarched * (3 + segments) + AO_DIRECTIONS.len() as u64 * 3 - (2 + 2)
        );
        assert_eq!(
            on.iterations_per_sample(Method::Phong),
            off.iterations_per_sample(Method::Phong)
        );
    }

    #[test]
    fn no_budget_is_one_unlimited_pass() {
        assert_eq!(bounds(0.5, 1.0).passes(Method::L1, None), (u32::MAX, 1));
    }

    #[test]
    fn passes_cover_the_longest_ray_within_the_budget() {
        for (step, shadow) in [(0.5, 1.0), (0.25, 0.5), (0.05, 0.05), (1e-3, 1e-3)] {
            let b = bounds(step, shadow);
            for &m in Method::ALL {
                let (per, n) = b.passes(m, Some(LOOP_BUDGET));
                assert!(
                    per as u64 * b.iterations_per_sample(m)
                        <= LOOP_BUDGET.max(b.iterations_per_sample(m))
                );
                assert!(
                    per as u64 * n as u64 >= b.primary_samples(),
                    "{m:?} {step} {shadow}"
                );
            }
        }
        // Phong casts no shadow rays: one pass at the default steps.
        assert_eq!(
            bounds(0.5, 1.0).passes(Method::Phong, Some(LOOP_BUDGET)).1,
            1
        );
    }
}
