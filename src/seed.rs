//! Seeds: the one SplitMix64 of the crate, and the name tables of its enums.
//!
//! Episodes, suites, samplers, training streams and the renderer's grain all derive their seeds
//! through [`splitmix`], so a change to the mixing is made in one place.

/// The golden-ratio increment of SplitMix64 (2^64 / phi).
pub const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64 (Steele, Lea and Flood 2014): the output for generator state `z`, i.e. `z + GOLDEN`
/// through the bijective 64-bit finaliser. Successive states `z, z + GOLDEN, ...` give the
/// generator's stream; one call hashes a 64-bit value.
pub const fn splitmix(z: u64) -> u64 {
    let mut z = z.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seed for the stream `b` of seed `a`: decorrelates the seeds of episodes, suites and
/// samplers (`splitmix` of `a ^ (b * GOLDEN + 0x632B_E59B_D9B4_E001)`, the values every
/// benchmark in this repository was run with).
pub const fn mix_seed(a: u64, b: u64) -> u64 {
    splitmix((a ^ b.wrapping_mul(GOLDEN).wrapping_add(0x632B_E59B_D9B4_E001)).wrapping_sub(GOLDEN))
}

/// One name table per enum: `named_enum!(Type, "what", { Variant => "name", ... })` gives
/// `Type::NAMES` (every variant with its name, in order), `Type::name()` and `FromStr`, whose
/// error lists the names (`unknown what 'x' (expected one of a, b, c)`).
#[macro_export]
macro_rules! named_enum {
    ($ty:ident, $what:literal, { $($var:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every variant with its name, in order.
            pub const NAMES: &'static [($ty, &'static str)] = &[$(($ty::$var, $name)),+];

            /// The variant's name (CLI, JSON, file names).
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$var => $name),+
                }
            }
        }

        impl ::std::str::FromStr for $ty {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                Self::NAMES.iter().find(|(_, n)| *n == s).map(|&(v, _)| v).ok_or_else(|| {
                    format!(
                        "unknown {} '{s}' (expected one of {})",
                        $what,
                        Self::NAMES.iter().map(|(_, n)| *n).collect::<Vec<_>>().join(", ")
                    )
                })
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_the_reference_stream() {
        // First outputs of SplitMix64 seeded with 0 (the published test vector).
        assert_eq!(splitmix(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix(GOLDEN), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn mix_seed_keeps_its_values() {
        // The former eval::mix_seed, written out.
        let old = |a: u64, b: u64| {
            let mut z = a ^ b.wrapping_mul(GOLDEN).wrapping_add(0x632B_E59B_D9B4_E001);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        for (a, b) in [(0, 0), (2023, 1), (u64::MAX, 7), (12345, 999)] {
            assert_eq!(mix_seed(a, b), old(a, b));
        }
    }

    #[test]
    fn the_other_copies_are_splitmix_too() {
        // render.rs's grain hash is splitmix itself; train.rs's mix is splitmix of a combination.
        let finalise = |mut z: u64| {
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        let render_hash = |z: u64| finalise(z.wrapping_add(GOLDEN));
        let train_mix = |a: u64, b: u64| finalise(a.wrapping_mul(GOLDEN) ^ b.wrapping_add(0xD1B5_4A32_D192_ED03));
        for (a, b) in [(0, 0), (7, 0xbc), (u64::MAX, 3)] {
            assert_eq!(render_hash(a), splitmix(a));
            assert_eq!(train_mix(a, b), splitmix((a.wrapping_mul(GOLDEN) ^ b.wrapping_add(0xD1B5_4A32_D192_ED03)).wrapping_sub(GOLDEN)));
        }
    }
}
