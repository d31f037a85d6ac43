//! The platform class results are bit-identical within. Results are the same bits on every
//! x86-64 CPU with AVX2 and FMA, with or without AVX-512 and whatever its caches (faer's
//! kernels sum each output element in one fused chain in k order, in k-blocks of 512; the
//! element-wise kernels' copies sum in the same order), on the same glibc and libmujoco build.
//! They differ on x86-64 without AVX2/FMA (faer falls back to unfused products, glibc to other
//! `exp`/`log` copies) and on aarch64 (Debian's arm64 libmujoco fuses multiply-adds). The
//! class is recorded in every `meta.json` and in the regression golden file's header.

use serde::{Deserialize, Serialize};

/// What the bits of a result depend on besides the configuration.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlatformClass {
    /// `x86_64`, `aarch64`, …
    pub arch: String,
    /// Whether the CPU has AVX2 and FMA (always false off x86-64).
    pub avx2_fma: bool,
    /// The C library's version (glibc's `exp`/`log`).
    pub glibc: String,
    /// The linked MuJoCo library's version.
    pub libmujoco: String,
}

impl PlatformClass {
    /// The class of the machine this runs on.
    #[must_use]
    pub fn this_machine() -> Self {
        Self {
            arch: std::env::consts::ARCH.to_owned(),
            avx2_fma: avx2_fma(),
            glibc: super::mujoco::c_library_version(),
            libmujoco: super::mujoco::version_string(super::mujoco::library_version()),
        }
    }
}

impl std::fmt::Display for PlatformClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let vector = if self.avx2_fma { "with AVX2+FMA" } else { "without AVX2+FMA" };
        write!(f, "{} {vector}, glibc {}, libmujoco {}", self.arch, self.glibc, self.libmujoco)
    }
}

#[cfg(target_arch = "x86_64")]
fn avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

#[cfg(not(target_arch = "x86_64"))]
fn avx2_fma() -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_machine_names_its_class() {
        let class = PlatformClass::this_machine();
        assert_eq!(class.libmujoco, "2.2.2");
        assert!(class.glibc.starts_with("2."), "{class}");
        let text = class.to_string();
        assert!(text.starts_with(std::env::consts::ARCH) && text.contains("AVX2+FMA"), "{text}");
    }
}
