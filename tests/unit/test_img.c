/* placeholder until the image tests land (being written now) */
#include "util.h"

Suite *suite_img(void)
{
    return suite_create("img");
}
