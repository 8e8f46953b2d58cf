/* libFuzzer target: the midframe-rig/1 reader (src/rig.c, mf_rig_read_memory).
 * An accepted rig has every joint and every given end finite.
 * Seed corpus: tests/corpus/rig/. Run with `make fuzz` (scripts/fuzz.sh). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_json.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mf_rig rig;
    mf_error err;
    memset(&err, 0, sizeof err);
    mf_status status = mf_rig_read_memory(data, size, "fuzz", &rig, &err);
    if (status != MF_OK)
        fuzz_check_failure(status, &err);
    else
        fuzz_check_rig(&rig);
    return 0;
}
