// SSE2 where the target has it: every x86-64 compiler (GCC and Clang say so with __SSE2__, MSVC
// with _M_X64). Elsewhere (ARM: phones, consoles, Apple silicon) the portable loops beside each
// SSE2 block run, and give the same results bit for bit (scripts/test_aarch64.sh runs the
// runtime's tests on 64-bit ARM).
#pragma once

#if defined(__SSE2__) || defined(_M_X64) || (defined(_M_IX86_FP) && _M_IX86_FP >= 2)
#define MOCAPDB_SSE2 1
#include <emmintrin.h>
#endif
