#include "panohead/perception/process_memory.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdlib>
#include <cstring>
#include <memory>

namespace panohead::perception {
namespace {

long minor_faults() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_minflt;
}

TEST(ProcessMemory, AFrameSizedBufferFreedAndAllocatedAgainIsNotFaultedInAgain) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "the allocator policy is glibc's (elsewhere retain_freed_memory is a no-op)";
#else
  ASSERT_TRUE(retain_freed_memory());
  // Eight 1 MB blocks (two panorama frames' worth of float images), freed and allocated again as a
  // frame loop does: 2048 pages; with glibc's default policy each round trip faults them all in.
  constexpr std::size_t kBlock = 1 << 20, kBlocks = 8;
  long faults_after_first = 0;
  for (int round = 0; round < 4; ++round) {
    const long before = minor_faults();
    std::unique_ptr<char[]> blocks[kBlocks];
    for (auto& b : blocks) {
      b.reset(new char[kBlock]);
      std::memset(b.get(), round + 1, kBlock);
    }
    if (round > 0) faults_after_first += minor_faults() - before;
  }
  EXPECT_LT(faults_after_first, 64);  // 3 rounds × 2048 pages would fault without the policy
#endif
}

}  // namespace
}  // namespace panohead::perception
