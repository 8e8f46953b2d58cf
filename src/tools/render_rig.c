/* The preview of an automatic rig (placeholder: the preview helper replaces it). */
#include <assert.h>

#include "base/internal.h"
#include "midframe_tools.h"

mf_status mf_render_rig_preview(const mf_rig_preview *preview, int32_t size, mf_image **out_image,
                                mf_error *err)
{
    assert(preview && out_image);
    (void)size;
    *out_image = NULL;
    return mf__error_set(err, MF_ERROR_INTERNAL, "rig preview: not built yet");
}

mf_status mf_render_write_rig_preview(const char *path, const mf_rig_preview *preview, mf_error *err)
{
    mf_image *image = NULL;
    mf_status s = mf_render_rig_preview(preview, 512, &image, err);
    if (s == MF_OK)
        s = mf_image_write_png(path, image, err);
    mf_image_free(image);
    return s;
}
