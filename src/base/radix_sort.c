/* The library's one sort of integer keys: a stable least-significant-digit
 * radix sort (Knuth, TAOCP vol. 3, 5.2.5) a byte at a time, all eight
 * histograms counted in one pass and the passes whose byte is the same in
 * every key skipped. Sorts the Morton codes of the surface index and the
 * refinement, and the edge keys of mf_mesh_compute_stats. */
#include <string.h>

#include "base/radix_sort.h"

void mf__radix_sort(uint64_t *codes, uint32_t *ids, size_t count, uint64_t *scratch_codes, uint32_t *scratch_ids)
{
    if (count == 0)
        return;
    size_t histogram[8][256];
    memset(histogram, 0, sizeof histogram);
    for (size_t i = 0; i < count; i++)
        for (int byte = 0; byte < 8; byte++)
            histogram[byte][(codes[i] >> (8 * byte)) & 0xFF]++;
    uint64_t *from_codes = codes, *to_codes = scratch_codes;
    uint32_t *from_ids = ids, *to_ids = scratch_ids;
    for (int byte = 0; byte < 8; byte++) {
        int shift = 8 * byte;
        if (histogram[byte][(codes[0] >> shift) & 0xFF] == count)
            continue; /* every code has this byte: the order stays */
        size_t start[256], sum = 0;
        for (int b = 0; b < 256; b++) {
            start[b] = sum;
            sum += histogram[byte][b];
        }
        for (size_t i = 0; i < count; i++) {
            size_t to = start[(from_codes[i] >> shift) & 0xFF]++;
            to_codes[to] = from_codes[i];
            to_ids[to] = from_ids[i];
        }
        uint64_t *swap_codes = from_codes;
        from_codes = to_codes;
        to_codes = swap_codes;
        uint32_t *swap_ids = from_ids;
        from_ids = to_ids;
        to_ids = swap_ids;
    }
    if (from_codes != codes) {
        memcpy(codes, from_codes, count * sizeof *codes);
        memcpy(ids, from_ids, count * sizeof *ids);
    }
}

