#include "panohead/perception/process_memory.hpp"

#include <cstdlib>  // defines __GLIBC__ on glibc (through <features.h>)

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace panohead::perception {

bool retain_freed_memory() {
#if defined(__GLIBC__)
  // Setting either threshold also stops glibc adapting them (so both are set): blocks below 32 MB
  // (glibc's largest mmap threshold on 64-bit: half a thread arena's heap) come from the heap and
  // stay there.
  constexpr int kMmapThresholdBytes = 32 * 1024 * 1024;
  constexpr int kTrimThresholdBytes = 256 * 1024 * 1024;
  return mallopt(M_MMAP_THRESHOLD, kMmapThresholdBytes) == 1 && mallopt(M_TRIM_THRESHOLD, kTrimThresholdBytes) == 1;
#else
  return false;
#endif
}

}  // namespace panohead::perception
