/*
 * MF_API marks the functions of midframe's public API (midframe.h and
 * midframe_tools.h). The libraries are built with -fvisibility=hidden, so
 * the shared libraries export exactly these functions; everything else
 * (the mf__ helpers, the src/<layer>/ internal headers) stays inside them.
 * scripts/add-mf-api.sh puts MF_API above every declaration that lacks it.
 */
#ifndef MIDFRAME_EXPORT_H
#define MIDFRAME_EXPORT_H

#if defined(__GNUC__) || defined(__clang__)
#define MF_API __attribute__((visibility("default")))
#else
#define MF_API
#endif

#endif /* MIDFRAME_EXPORT_H */
