//! GPU renderer for lumivol: wgpu compute kernels mirroring `lumivol-core` (arrives with the GPU issue).
