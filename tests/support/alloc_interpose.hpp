// Replacement allocation functions for the default build; include in exactly ONE file of a suite
// (they are definitions). They forward to glibc's __libc_* entry points and count each call into
// tests/support/alloc_counter. Under ASan/TSan this header defines nothing: the sanitizer owns
// malloc there, and alloc_counter uses its hooks instead.
#pragma once

#include "tests/support/alloc_counter.hpp"

#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#include <cstddef>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
    teleop::test::detail::note_allocation();
    return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
    teleop::test::detail::note_allocation();
    return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
    teleop::test::detail::note_allocation();
    return __libc_realloc(p, n);
}
void free(void* p) {
    if (p) teleop::test::detail::note_free();
    __libc_free(p);
}
}

namespace teleop::test::detail {
inline void* counted_new(std::size_t n, std::size_t align) {
    note_allocation();
    if (n == 0) n = 1;
    void* p = align > alignof(std::max_align_t) ? __libc_memalign(align, n) : __libc_malloc(n);
    if (!p) throw std::bad_alloc();
    return p;
}
inline void counted_delete(void* p) noexcept {
    if (p) note_free();
    __libc_free(p);
}
struct InterposerMark {
    InterposerMark() { interposer_linked = true; }
};
static const InterposerMark interposer_mark;
}  // namespace teleop::test::detail

void* operator new(std::size_t n) { return teleop::test::detail::counted_new(n, 0); }
void* operator new[](std::size_t n) { return teleop::test::detail::counted_new(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return teleop::test::detail::counted_new(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return teleop::test::detail::counted_new(n, static_cast<std::size_t>(a)); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
    try { return teleop::test::detail::counted_new(n, 0); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
    try { return teleop::test::detail::counted_new(n, 0); } catch (...) { return nullptr; }
}
void operator delete(void* p) noexcept { teleop::test::detail::counted_delete(p); }
void operator delete[](void* p) noexcept { teleop::test::detail::counted_delete(p); }
void operator delete(void* p, std::size_t) noexcept { teleop::test::detail::counted_delete(p); }
void operator delete[](void* p, std::size_t) noexcept { teleop::test::detail::counted_delete(p); }
void operator delete(void* p, std::align_val_t) noexcept { teleop::test::detail::counted_delete(p); }
void operator delete[](void* p, std::align_val_t) noexcept { teleop::test::detail::counted_delete(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { teleop::test::detail::counted_delete(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { teleop::test::detail::counted_delete(p); }
#endif
