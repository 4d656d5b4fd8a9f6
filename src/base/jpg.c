/* jpg: libjpeg's errors without exit() or printing (jpg.h). */
#include "jpg.h"

static void jpg_fail(j_common_ptr c)
{
    jpg_err *je = (jpg_err *)c->err;
    (*c->err->format_message)(c, je->msg);
    longjmp(je->jump, 1);
}

static void jpg_quiet(j_common_ptr c)
{
    (void)c; /* libjpeg would print on stderr */
}

struct jpeg_error_mgr *jpg_err_init(jpg_err *je)
{
    struct jpeg_error_mgr *m = jpeg_std_error(&je->mgr);
    m->error_exit = jpg_fail;
    m->output_message = jpg_quiet;
    je->msg[0] = 0;
    return m;
}
