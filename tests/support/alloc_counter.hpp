// Counts heap allocations for "no allocation on the hot path" tests, in every build variant:
//  - default build: malloc/calloc/realloc/free and every operator new/delete are replaced by the
//    definitions in tests/support/alloc_interpose.hpp, which a suite includes in exactly one of
//    its files (they cannot live in this module's archive: the linker would pull them into every
//    suite that merely calls operator new);
//  - ASan/TSan builds: replacing malloc would fight the sanitizer's own allocator, so the counter
//    registers __sanitizer_install_malloc_and_free_hooks instead, which see the same calls.
#pragma once

#include <cstdint>

namespace teleop::test {

struct AllocCounts {
    std::uint64_t allocations = 0;  // malloc, calloc, realloc, operator new (all forms)
    std::uint64_t frees = 0;        // free, operator delete (non-null)
};

// Starts counting; false (with `why` set) if no mechanism is active, e.g. a default-build suite
// that forgot to include alloc_interpose.hpp. Idempotent.
bool alloc_counter_start(const char** why);
AllocCounts alloc_counts();
const char* alloc_counter_mechanism();

namespace detail {
void note_allocation() noexcept;
void note_free() noexcept;
extern bool interposer_linked;  // set by alloc_interpose.hpp's static initialiser
}  // namespace detail

}  // namespace teleop::test
