/* Helpers for the cmocka test programs. Include after <cmocka.h>'s prerequisites. */
#ifndef MF_TEST_SUPPORT_H
#define MF_TEST_SUPPORT_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "midframe_tools.h"

/* Creates a fresh, empty temporary directory for one test; returns its path
 * (static storage, valid until the next call). */
const char *mf_test_make_tmpdir(const char *tag);

/* Joins dir and name into a static buffer (valid until the next call, 4 slots rotate). */
const char *mf_test_join(const char *dir, const char *name);

/* Writes size bytes to path; fails the test on error. */
void mf_test_write_file(const char *path, const void *data, size_t size);
/* Writes a NUL-terminated string to path. */
void mf_test_write_text(const char *path, const char *text);

/* Runs a shell command (printf-style) and returns its exit status (-1 if it did not exit). */
int mf_test_system(const char *format, ...);

/* Path of the midframe program under test. */
const char *mf_test_cli(void);

/* Path of a file under ../shared/data, or NULL when that file or folder is absent. */
const char *mf_test_shared(const char *relative);

/* An axis-aligned closed box: 8 vertices, 12 outward-facing triangles. Caller frees. */
mf_mesh *mf_test_make_box(const float min[3], const float max[3]);

#define MF_TEST_SKIP_UNLESS(cond)                                                                    \
    do {                                                                                            \
        if (!(cond)) {                                                                              \
            print_message("skipped: %s\n", #cond);                                                  \
            skip();                                                                                 \
        }                                                                                           \
    } while (0)

#endif
