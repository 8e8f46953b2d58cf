/* libFuzzer target: the labels reader (src/rig.c, mf_labels_read_memory).
 * Accepted labels are at least one, each a segment index 0..9, no more
 * than the lines of the input.
 * Seed corpus: tests/corpus/labels/. Run with `make fuzz` (scripts/fuzz.sh). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_json.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t *labels = NULL;
    size_t count = 0;
    mf_error err;
    memset(&err, 0, sizeof err);
    mf_status status = mf_labels_read_memory(data, size, "fuzz", &labels, &count, &err);
    if (status != MF_OK) {
        fuzz_check_failure(status, &err);
        fuzz_require(labels == NULL && count == 0, "nothing returned on failure");
        return 0;
    }
    size_t lines = 1;
    for (size_t i = 0; i < size; i++)
        lines += data[i] == '\n';
    fuzz_require(count >= 1 && count <= lines, "one label per line");
    for (size_t i = 0; i < count; i++)
        fuzz_require(labels[i] < MF_SEGMENT_COUNT, "labels are segment indices");
    free(labels);
    return 0;
}
