/* splitmix64 (Steele, Lea and Flood, "Fast Splittable Pseudorandom Number
 * Generators", OOPSLA 2014; the finaliser of Java's SplittableRandom), the
 * library's one generator. */
#include "base/rng.h"

uint64_t mf__splitmix64_next(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

double mf__rng_unit(uint64_t *state)
{
    return (double)(mf__splitmix64_next(state) >> 11) * 0x1.0p-53;
}
