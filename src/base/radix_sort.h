/* A stable radix sort of 64-bit keys carrying a 32-bit payload
 * (radix_sort.c). Internal to the library. */
#ifndef MF_RADIX_SORT_H
#define MF_RADIX_SORT_H

#include <stddef.h>
#include <stdint.h>

/* Sorts the (codes[i], ids[i]) pairs by code, ascending; pairs with equal
 * codes keep their order (stable, so deterministic). scratch_codes,
 * scratch_ids: count entries each, contents left undefined. */
void mf__radix_sort(uint64_t *codes, uint32_t *ids, size_t count, uint64_t *scratch_codes, uint32_t *scratch_ids);

#endif
