//! The list of rendering methods and what each one is: one arm of [`methods!`] per
//! method, with its name, label, module (CPU module and kernel file), inputs and the ground truth it is judged
//! against. The CLI, the viewer, `bench`, `study`, `cargo bench` and the tests iterate
//! over [`Method::ALL`], and the march reaches the method's module through
//! [`Method::light_sample`] and [`Method::source`]; adding a method is one arm here, one
//! Rust module (its light and source) and one WGSL file (its kernel) of the same name,
//! the module's `pub mod` line and its kernel's `include_str!` in lumivol-render.

use glam::Vec3;

use crate::prepared::PreparedScene;
use crate::sample::VolumeSample;
use crate::source::{LightSample, Source};

/// Which path-traced ground truth a method approximates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Truth {
    /// `max_depth = 1`: single scattering with shadows.
    Single,
    /// Unlimited depth: all orders of scattering.
    Multiple,
}

macro_rules! methods {
    ($(
        $(#[$doc:meta])*
        $arm:ident {
            name: $name:literal,
            label: $label:literal,
            module: $module:ident,
            truth: $truth:ident,
            shadows: $shadows:literal,
            scatter_samples: $samples:literal,
            series: $series:literal $(,)?
        }
    ),* $(,)?) => {
        /// An interactive rendering model (the path tracer is separate: [`crate::path`]).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Method {
            $($(#[$doc])* $arm,)*
        }

        impl Method {
            /// Every interactive method, in the order the CLI, the viewer and the study list them.
            pub const ALL: &'static [Method] = &[$(Method::$arm),*];

            /// The name on the command line, in JSON output and in the study's CSV.
            pub fn name(self) -> &'static str {
                match self { $(Method::$arm => $name,)* }
            }

            /// A short label for people (viewer, charts).
            pub fn label(self) -> &'static str {
                match self { $(Method::$arm => $label,)* }
            }

            /// The kernel's file name in `shaders/` (and the CPU module's name).
            pub fn kernel(self) -> &'static str {
                match self { $(Method::$arm => stringify!($module),)* }
            }

            /// The method's light at world point `x` (a step's light point, mm) with
            /// extinction `sigma` (per mm) there: its module's `light_sample`.
            #[inline]
            pub fn light_sample(self, scene: &PreparedScene, x: Vec3, sigma: f32) -> LightSample {
                match self { $(Method::$arm => crate::$module::light_sample(scene, x, sigma),)* }
            }

            /// The method's [`Source`] for volume `index`'s sample `vs` at world point
            /// `x`, seen from `to_eye` and lit by `light`: its module's `source`.
            #[inline]
            pub fn source(
                self,
                scene: &PreparedScene,
                index: usize,
                x: Vec3,
                vs: &VolumeSample,
                to_eye: Vec3,
                light: &LightSample,
            ) -> Source {
                match self {
                    $(Method::$arm => crate::$module::source(scene, index, x, vs, to_eye, light),)*
                }
            }

            /// The ground truth this method is meant to approach.
            pub fn truth(self) -> Truth {
                match self { $(Method::$arm => Truth::$truth,)* }
            }

            /// Whether the method casts shadow rays to the light.
            pub fn shadows(self) -> bool {
                match self { $(Method::$arm => $shadows,)* }
            }

            /// Whether `settings.max_scatter_samples` changes what it computes.
            pub fn uses_scatter_samples(self) -> bool {
                match self { $(Method::$arm => $samples,)* }
            }

            /// Whether its light marches the first `AO_SERIES_COUNT` occlusion
            /// directions even with the ambient off (L2's multiple-scattering series).
            pub fn uses_series(self) -> bool {
                match self { $(Method::$arm => $series,)* }
            }
        }
    };
}

methods! {
    /// Local shading, no shadows: the light arrives unattenuated everywhere.
    Phong {
        name: "phong", label: "Phong", module: phong, truth: Single,
        shadows: false, scatter_samples: false, series: false,
    },
    /// Phong's source term lit through a shadow ray to the light, with occluded
    /// ambient: single scattering with shadows.
    L1 {
        name: "l1", label: "L1 shadows", module: l1, truth: Single,
        shadows: true, scatter_samples: false, series: false,
    },
    /// The paper's reading of L2: L1 plus the gradient-guided scatter samples.
    L2Paper {
        name: "l2-paper", label: "L2 (paper)", module: l2_paper, truth: Multiple,
        shadows: true, scatter_samples: true, series: false,
    },
    /// L1 plus all higher orders of scattering, from the shadow ray's optical depth and
    /// the surroundings that the occlusion rays see.
    L2 {
        name: "l2", label: "L2 multiple scattering", module: l2, truth: Multiple,
        shadows: true, scatter_samples: false, series: true,
    },
}

impl Method {
    /// Parses a command-line name.
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.iter().copied().find(|m| m.name() == name)
    }

    /// The names of all methods, comma-separated (for help and error messages).
    pub fn names() -> String {
        Method::ALL
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        for &m in Method::ALL {
            assert_eq!(Method::from_name(m.name()), Some(m));
        }
        let mut names: Vec<_> = Method::ALL.iter().map(|m| m.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Method::ALL.len());
        assert_eq!(Method::from_name("l3"), None);
    }
}
