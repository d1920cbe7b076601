//! Deterministic random numbers shared with the kernels (`shaders/common/math.wgsl`).
//!
//! The jitter of the first sample of each ray and the path tracer's streams are pure
//! functions of (seed, pixel, sample), so renders repeat exactly for a seed on any
//! number of threads, and the GPU can reproduce the CPU's jitter bit for bit.

/// PCG hash (Jarzynski & Olano 2020): a well-mixed 32-bit permutation.
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// Maps the top 24 bits of `v` to a float in `[0, 1)`, exactly representable in f32.
pub fn unit_float(v: u32) -> f32 {
    (v >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Per-pixel jitter in `[0, 1)` of the first primary sample, in units of the step.
pub fn pixel_jitter(seed: u32, x: u32, y: u32) -> f32 {
    unit_float(pcg_hash(x ^ pcg_hash(y ^ pcg_hash(seed))))
}

/// The jitter seed of frame `frame` of a refinement (the average of march frames with
/// new jitter, `lumivol_render::Renderer::refine`): frame 0 is the scene's own seed, so
/// a refinement starts from the plain frame.
pub fn frame_seed(seed: u32, frame: u32) -> u32 {
    seed.wrapping_add(frame)
}

/// A PCG32 stream for the path tracer: one per (seed, pixel, sample).
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
}

impl Rng {
    /// A stream determined by `seed`, the pixel index and the sample index.
    pub fn new(seed: u32, pixel: u32, sample: u32) -> Self {
        let stream = (u64::from(pixel) << 32) | u64::from(sample);
        let mut rng = Rng {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng
            .state
            .wrapping_add(u64::from(pcg_hash(seed)) ^ 0x853c_49e6_748f_ea9b);
        rng.next_u32();
        rng
    }

    /// The next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// A uniform float in `[0, 1)`.
    pub fn next_f32(&mut self) -> f32 {
        unit_float(self.next_u32())
    }
}

/// The path tracer's stream for one sample of one pixel (`pixel = y·width + x`): the
/// same 64-bit PCG32 state on the CPU and, as (low, high) u32 pairs, on the GPU
/// (`shaders/common/rng.wgsl`), so both trace the same paths from the same numbers.
#[inline]
pub fn path_stream(seed: u32, pixel: u32, sample: u32) -> Rng {
    Rng::new(seed, pixel, sample)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jitter_is_uniform_enough() {
        let n = 256u32;
        let mut hist = [0u32; 8];
        for y in 0..n {
            for x in 0..n {
                let j = pixel_jitter(7, x, y);
                assert!((0.0..1.0).contains(&j));
                hist[(j * 8.0) as usize] += 1;
            }
        }
        let expect = (n * n / 8) as f32;
        for h in hist {
            assert!((h as f32 - expect).abs() / expect < 0.05, "{hist:?}");
        }
    }

    #[test]
    fn streams_differ_by_pixel_and_sample() {
        let a: Vec<u32> = (0..4).map(|_| Rng::new(1, 0, 0).next_u32()).collect();
        assert!(
            a.iter().all(|&v| v == a[0]),
            "a stream repeats for equal keys"
        );
        assert_ne!(Rng::new(1, 0, 0).next_u32(), Rng::new(1, 1, 0).next_u32());
        assert_ne!(Rng::new(1, 0, 0).next_u32(), Rng::new(1, 0, 1).next_u32());
        assert_ne!(Rng::new(1, 0, 0).next_u32(), Rng::new(2, 0, 0).next_u32());
    }
}
