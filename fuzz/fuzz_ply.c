/* libFuzzer target: the PLY reader (src/ply.c) through mf_mesh_read_memory,
 * with the checks and the write/read round trip of fuzz_mesh.h.
 * Seed corpus: tests/corpus/ply/. Run with `make fuzz` (scripts/fuzz.sh). */
#include <stddef.h>
#include <stdint.h>

#include "fuzz_mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_mesh_input(data, size, MF_MESH_FORMAT_PLY);
    return 0;
}
