// Keeps the analysis' large buffers in the process for the next request instead of handing them
// back to the kernel. glibc serves an allocation of 32 MB or more, and after a free of such a
// block (its threshold adapts) anything above its current threshold, by mmap, and returns freed
// memory at the top of the heap past a trim threshold: each ingest then takes its strain fields,
// smoothed positions and Gram matrices (several MB each) from fresh pages, and the page faults
// and zeroing of those pages cost about a sixth of an ingest's CPU (docs/benchmarks.md#service).
#ifndef GALLOP_SERVER_ALLOCATOR_REUSE_H_
#define GALLOP_SERVER_ALLOCATOR_REUSE_H_

namespace gallop::server {

// Blocks below kReuseMmapThreshold come from the heap and up to kReuseTrimThreshold of free
// memory at its top stays mapped, so a later request of the same sizes reuses those pages. At
// most `arenas` malloc arenas (>= 1; gallopd passes its available cores, of which the analysis
// slots take one each): glibc's default of 8 per core lets each request thread keep its own
// arena and its own retained pages, which on two cores grew the peak memory of ten ingests from
// 130-140 MB to 200 MB, while two arenas kept it at 119 MB (docs/benchmarks.md#service). Keeps
// the caller's own settings when GLIBC_TUNABLES names a glibc.malloc tunable; does nothing on a
// C library other than glibc. Returns whether it changed the settings.
bool ReuseFreedAnalysisBuffers(int arenas);

inline constexpr int kReuseMmapThreshold = 32 << 20;  // bytes; glibc's largest adaptive one
inline constexpr int kReuseTrimThreshold = 32 << 20;  // bytes

}  // namespace gallop::server

#endif  // GALLOP_SERVER_ALLOCATOR_REUSE_H_
