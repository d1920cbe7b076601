//! CPU reference math for lumivol.
//!
//! Everything a frame needs, written as small named functions that the WGSL kernels in
//! `shaders/` mirror one for one: sampling and classification of volumes placed by their
//! affines in world millimetres, gradients, the Henyey–Greenstein phase function, the
//! Phong / L1 / L2 source terms, front-to-back compositing, and a Monte Carlo path tracer
//! used as ground truth. See `docs/method.md` for the model these functions implement.
//!
//! No GPU code lives here. The file formats (loaders, scene files, PNG/EXR, the `mni`
//! demo's data) sit behind the default `io` feature, so that the GPU renderer builds
//! without them.

pub mod camera;
pub mod clip;
pub mod compare;
#[cfg(feature = "io")]
pub mod decode;
pub mod demo;
#[cfg(feature = "io")]
pub mod dicom_io;
pub mod display;
pub mod error;
#[cfg(feature = "io")]
#[doc(hidden)]
pub mod fuzz_entry;
pub mod gradient;
pub mod image;
pub mod l1;
pub mod l2;
pub mod l2_paper;
pub mod light;
#[cfg(feature = "io")]
pub mod load;
pub mod majorant;
pub mod march;
pub mod math;
pub mod media;
pub mod method;
#[cfg(feature = "io")]
pub mod nifti_io;
#[cfg(feature = "io")]
pub mod nrrd_io;
pub mod path;
pub mod phase;
pub mod phong;
pub mod pool;
pub mod prepared;
pub mod progress;
#[cfg(feature = "io")]
pub mod raw_io;
pub mod rng;
pub mod sample;
pub mod scene;
#[cfg(feature = "io")]
pub mod scene_file;
pub mod settings;
pub mod shading;
pub mod shadow;
pub mod source;
pub mod transfer;
pub mod traversal;
#[cfg(feature = "io")]
pub mod truths;
pub mod volume;
#[cfg(feature = "io")]
pub mod whole_file;
pub mod world_grid;

pub use camera::Camera;
pub use error::{Error, Result};
pub use image::Image;
pub use light::Light;
pub use method::{Method, Truth};
pub use scene::{Scene, SceneVolume};
pub use settings::RenderSettings;
pub use transfer::TransferFunction;
pub use volume::{VolumeData, Voxels};
