// CMocka for C++ suites: Debian 12's cmocka.h (1.1.5) has no extern "C" guard and needs the
// headers below included first, so every suite includes this instead of cmocka.h.
#pragma once

#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <setjmp.h>

extern "C" {
#include <cmocka.h>
}
