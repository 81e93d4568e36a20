//! What this CPU offers beyond the baseline: the SIMD paths of the segment
//! costs ask here, once per table or workspace, and run the same arithmetic
//! (no FMA) either way, so every path gives the same bits.

/// Whether this CPU has AVX2 (four f64 per instruction).
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
