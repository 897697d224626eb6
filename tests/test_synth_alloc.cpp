// After its first frame, a SyntheticSource renders without touching the heap: counted at
// malloc itself (glibc), so that OpenCV's own allocator is seen as well as operator new.
#include <catch2/catch.hpp>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <utility>

#include <opencv2/core.hpp>

#include <otrack/synth.hpp>

namespace {
std::atomic<long> g_allocations{0};
}

#if defined(__GLIBC__)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : ENOMEM;
}
void free(void* p) { __libc_free(p); }
}
#endif

TEST_CASE("synthetic frames allocate nothing after the first") {
#if !defined(__GLIBC__)
  WARN("skipped: counts allocations through glibc's malloc");
  return;
#endif
  {
    // The counter sees OpenCV's allocator, not only operator new.
    const long before = g_allocations.load();
    const cv::Mat probe(16, 16, CV_8UC3);
    CHECK(g_allocations.load() > before);
  }
  // Occluders and sub-frame blur in one scene, textures in the other.
  for (const auto& [name, blur] : {std::pair{"occluded", true}, std::pair{"aruco", false}}) {
    {
      otrack::SceneConfig cfg = otrack::scene_preset(name);
      cfg.motion_blur.enabled = blur;
      otrack::SyntheticSource source(cfg);
      source.seek(18);  // the occluded scene's disc comes in at frame 20
      REQUIRE(source.next());
      const long before = g_allocations.load();
      int frames = 0;
      for (int i = 0; i < 11; ++i) {
        const auto frame = source.next();
        if (frame && source.truth().sequence == frame->stamp.sequence) ++frames;
      }
      const long after = g_allocations.load();
      CAPTURE(name, blur, frames);
      CHECK(frames == 11);
      CHECK(after - before == 0);
    }
  }
}
