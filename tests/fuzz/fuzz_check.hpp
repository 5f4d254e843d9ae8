// What a fuzz target asserts besides "no crash, no sanitizer report": a property of the code under
// test that must hold for every input (a decoder's round trip, a counter that adds up). A broken
// property aborts, so libFuzzer saves the input as a crash artifact like any other finding.
#pragma once

#include <cstdio>
#include <cstdlib>

#define FUZZ_REQUIRE(cond)                                                                  \
    do {                                                                                    \
        if (!(cond)) {                                                                      \
            std::fprintf(stderr, "%s:%d: property failed: %s\n", __FILE__, __LINE__, #cond); \
            std::abort();                                                                   \
        }                                                                                   \
    } while (0)
