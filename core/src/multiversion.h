#pragma once
/// \file multiversion.h
/// \brief STSCULPT_MULTIVERSION: a hot loop compiled twice, for the x86-64 baseline that Debian
///        targets and for x86-64-v3 (AVX2, FMA, three-operand VEX encodings); the dynamic linker
///        picks the one the running CPU supports once, at load time (GCC function multi-versioning
///        through an ifunc). The v3 version fuses multiply-adds (most of its gain), so its results
///        may differ from the baseline's in the last bits, as they do between CPUs in any library
///        that dispatches on them; nothing compares a multi-versioned result with another
///        function's bit for bit. Elsewhere (other architectures, other compilers, sanitizer
///        builds, whose runtimes start after ifunc resolvers run) it expands to nothing.

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__ELF__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define STSCULPT_MULTIVERSION [[gnu::target_clones("arch=x86-64-v3", "default")]]
#else
#define STSCULPT_MULTIVERSION
#endif
