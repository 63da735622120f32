/* clones.h: CLONES, for hot loops cloned for AVX-512, AVX2 and baseline x86-64, the clone
 * picked once at load time.  No FMA contraction in ISO C mode, so per-element arithmetic
 * gives the same bits in every clone; only sums whose lane order follows the vector width
 * can differ.
 *
 * Implements docs/performance.md.
 */
#ifndef RUPERT_CLONES_H
#define RUPERT_CLONES_H

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define CLONES
#endif

#endif
