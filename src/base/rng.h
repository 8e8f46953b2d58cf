/* The library's pseudo-random numbers (rng.c): splitmix64, whose streams are
 * fixed by their seed, so synthetic frames and surface samples repeat
 * exactly. Internal to the library. */
#ifndef MF_RNG_H
#define MF_RNG_H

#include <stdint.h>

/* The next number of the stream whose state is *state (any value). */
uint64_t mf__splitmix64_next(uint64_t *state);

/* Uniform in [0, 1) with 53 random bits of the stream. */
double mf__rng_unit(uint64_t *state);

#endif
