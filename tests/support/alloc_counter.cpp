#include "tests/support/alloc_counter.hpp"

#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TELEOP_ALLOC_HOOKS 1
#if __has_include(<sanitizer/allocator_interface.h>)
#include <sanitizer/allocator_interface.h>
#else
// Debian's g++ ships libasan/libtsan without the sanitizer headers; this is the declaration from
// compiler-rt's <sanitizer/allocator_interface.h>, exported by both runtimes.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                          void (*free_hook)(const volatile void*));
#endif
#endif

namespace teleop::test {
namespace {

// Relaxed: the counts are read by the thread that checks them after joining or from the counting
// thread itself; the count, not an ordering, is what matters.
std::atomic<std::uint64_t> g_allocations{0};
std::atomic<std::uint64_t> g_frees{0};
std::atomic<bool> g_started{false};

#ifdef TELEOP_ALLOC_HOOKS
void malloc_hook(const volatile void*, std::size_t) { detail::note_allocation(); }
void free_hook(const volatile void* p) {
    if (p) detail::note_free();
}
#endif

}  // namespace

namespace detail {
bool interposer_linked = false;
void note_allocation() noexcept { g_allocations.fetch_add(1, std::memory_order_relaxed); }
void note_free() noexcept { g_frees.fetch_add(1, std::memory_order_relaxed); }
}  // namespace detail

bool alloc_counter_start(const char** why) {
    if (g_started.load()) return true;
#ifdef TELEOP_ALLOC_HOOKS
    if (__sanitizer_install_malloc_and_free_hooks(&malloc_hook, &free_hook) == 0) {
        if (why) *why = "__sanitizer_install_malloc_and_free_hooks found no free hook slot";
        return false;
    }
#else
    if (!detail::interposer_linked) {
        if (why) *why = "the suite does not include tests/support/alloc_interpose.hpp, so nothing counts";
        return false;
    }
#endif
    g_started.store(true);
    return true;
}

AllocCounts alloc_counts() {
    return AllocCounts{g_allocations.load(std::memory_order_relaxed), g_frees.load(std::memory_order_relaxed)};
}

const char* alloc_counter_mechanism() {
#ifdef TELEOP_ALLOC_HOOKS
    return "sanitizer allocator hooks";
#else
    return "malloc/operator new interposition";
#endif
}

}  // namespace teleop::test
