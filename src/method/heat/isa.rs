//! The instruction set of the stencil loops: the [`Simd`] choice of the options, and the
//! [`Isa`] the CPU has for it, detected at run time.

/// The instruction set of the stencil loops (x86_64 only; other targets use their baseline).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// The widest the CPU has.
    Best,
    /// AVX2 + FMA if the CPU has them.
    Avx2,
    /// The compile target's baseline.
    Baseline,
}

/// The instruction set the sweeps (and the score's loops, [`crate::method::score::score_fields`]) run with.
#[derive(Clone, Copy)]
pub(crate) enum Isa {
    #[cfg(target_arch = "x86_64")]
    Avx512,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    Baseline,
}

impl Isa {
    pub(crate) fn detect(simd: Simd) -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if simd == Simd::Best && std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl") {
                return Isa::Avx512;
            }
            if simd != Simd::Baseline && std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return Isa::Avx2;
            }
        }
        let _ = simd;
        Isa::Baseline
    }
}
