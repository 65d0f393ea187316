#pragma once
/// \file
/// PT_BEGIN_INTRINSICS_HEADERS / PT_END_INTRINSICS_HEADERS around the includes of the SIMD and x86
/// intrinsics headers (lanes.hpp, and Random123's philox.h in sampler.hpp, which pulls them in).
///
/// GCC 12's AVX-512 intrinsics initialise their "undefined" operands from themselves, which its own
/// -Wmaybe-uninitialized and -Wuninitialized then report wherever they are inlined (GCC bug 105593).
/// The warnings are silenced for those headers' lines only, and only for GCC: Clang has no
/// -Wmaybe-uninitialized and would reject the pragma under -Werror.

#if defined(__GNUC__) && !defined(__clang__)
#define PT_BEGIN_INTRINSICS_HEADERS                                                            \
    _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wmaybe-uninitialized\"") \
        _Pragma("GCC diagnostic ignored \"-Wuninitialized\"")
#define PT_END_INTRINSICS_HEADERS _Pragma("GCC diagnostic pop")
#else
#define PT_BEGIN_INTRINSICS_HEADERS
#define PT_END_INTRINSICS_HEADERS
#endif
