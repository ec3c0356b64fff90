//! Output buffers that are written in full.

/// A buffer of `n` values for a caller that writes every one, filled with NaN (so a value
/// left unwritten could not pass for data) rather than allocated zeroed.
///
/// Why not `vec![0.0; n]`: the Python extension's allocator (jemalloc) zeroes a large block
/// it reuses by handing its pages back to the kernel (`MADV_DONTNEED`), so every call's
/// first write to each page faulted: on the table-setting task about 170 page faults per
/// default segmentation (the features) and 54 per COS one (the unit tangents), a tenth of
/// the default's time on a virtual machine. A fill writes pages the process already has.
pub(crate) fn unwritten(n: usize) -> Vec<f64> {
    vec![f64::NAN; n]
}
