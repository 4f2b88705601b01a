#pragma once
// Process-wide allocator policy for the frame loop (vision_pc run / detect, bench_perception).

namespace panohead::perception {

// glibc hands freed heap memory back to the kernel once the free top of the heap exceeds a threshold
// that adapts to ≈ 2 × the largest freed block (here a 443 KB panorama image): the per-frame
// temporaries of the segmentation (≈ 11 MB per frame pair) were then page-faulted in afresh every
// frame, ≈ 2700 faults per pair (bench_perception, minor_page_faults_per_pair_median). This keeps
// freed memory (allocations up to 32 MB from the heap, trimmed only above 256 MB free), so the
// steady state faults nothing. Call once at start-up (the thresholds are process-wide).
// Elsewhere than glibc: no-op. Returns whether the policy was set.
bool retain_freed_memory();

}  // namespace panohead::perception
