//! Whether this CPU runs the crate's AVX2 kernels: checked once, overridable for checks.

/// Whether this CPU runs the AVX2 kernels (`friction`'s lane kernels, the cubature's
/// compression). Overridden to `false` by the environment variable `COMPUSH_NO_AVX2` (any
/// value), read once, so that the SSE2 path can be timed or checked on the same machine.
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2_enabled() -> bool {
    static ENABLED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ENABLED
        .get_or_init(|| std::env::var_os("COMPUSH_NO_AVX2").is_none() && std::arch::is_x86_feature_detected!("avx2"))
}

/// No AVX2 off x86-64: every kernel runs its portable lanes.
#[cfg(not(target_arch = "x86_64"))]
pub(crate) fn avx2_enabled() -> bool {
    false
}
