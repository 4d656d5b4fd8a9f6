#include "lib3ds_fix.h"

#include <string.h>

#include <lib3ds/quat.h>
#include <lib3ds/tracks.h>

/* doc/conventions.md: an end key's tangent is the half chord (the TCB weights
 * with the missing chord zero); lib3ds uses the full chord.  Correct
 * lib3ds' keys by that rule before comparing. */
static void fix_lin3(Lib3dsLin3Track *t)
{
    Lib3dsLin3Key *k0 = t->keyL, *kp = NULL, *kn;
    int i;
    if (!k0 || !k0->next || (t->flags & 3))
        return;
    for (kn = k0; kn->next; kn = kn->next)
        kp = kn;
    for (i = 0; i < 3; i++) {
        double kdp = 0.5 * (1 - k0->tcb.tens) * (1 - k0->tcb.cont) * (1 - k0->tcb.bias);
        double ksm = 0.5 * (1 - kn->tcb.tens) * (1 - kn->tcb.cont) * (1 + kn->tcb.bias);
        k0->dd[i] = (float)(kdp * (k0->next->value[i] - k0->value[i]));
        kn->ds[i] = (float)(ksm * (kn->value[i] - kp->value[i]));
    }
}

static void fix_lin1(Lib3dsLin1Track *t)
{
    Lib3dsLin1Key *k0 = t->keyL, *kp = NULL, *kn;
    if (!k0 || !k0->next || (t->flags & 3))
        return;
    for (kn = k0; kn->next; kn = kn->next)
        kp = kn;
    k0->dd = (float)(0.5 * (1 - k0->tcb.tens) * (1 - k0->tcb.cont) * (1 - k0->tcb.bias) *
                     (k0->next->value - k0->value));
    kn->ds = (float)(0.5 * (1 - kn->tcb.tens) * (1 - kn->tcb.cont) * (1 + kn->tcb.bias) *
                     (kn->value - kp->value));
}

static void fix_quat(Lib3dsQuatTrack *t)
{
    Lib3dsQuatKey *k0 = t->keyL, *kp = NULL, *kn;
    Lib3dsQuat q, d, e;
    int i;
    if (!k0 || !k0->next || (t->flags & 3))
        return;
    for (kn = k0; kn->next; kn = kn->next)
        kp = kn;
    {
        double kdp = 0.5 * (1 - k0->tcb.tens) * (1 - k0->tcb.cont) * (1 - k0->tcb.bias);
        lib3ds_quat_copy(q, k0->next->q);
        if (lib3ds_quat_dot(q, k0->q) < 0)
            lib3ds_quat_neg(q);
        lib3ds_quat_ln_dif(d, k0->q, q);
        for (i = 0; i < 4; i++)
            e[i] = (float)(0.5 * (kdp - 1) * d[i]);
        lib3ds_quat_exp(e);
        lib3ds_quat_mul(k0->dd, k0->q, e);
    }
    {
        double ksm = 0.5 * (1 - kn->tcb.tens) * (1 - kn->tcb.cont) * (1 + kn->tcb.bias);
        lib3ds_quat_copy(q, kp->q);
        if (lib3ds_quat_dot(q, kn->q) < 0)
            lib3ds_quat_neg(q);
        lib3ds_quat_ln_dif(d, q, kn->q);
        for (i = 0; i < 4; i++)
            e[i] = (float)(0.5 * (1 - ksm) * d[i]);
        lib3ds_quat_exp(e);
        lib3ds_quat_mul(kn->ds, kn->q, e);
    }
}

void l3fix_nodes(Lib3dsNode *n)
{
    for (; n; n = n->next) {
        switch (n->type) {
        case LIB3DS_OBJECT_NODE:
            fix_lin3(&n->data.object.pos_track);
            fix_lin3(&n->data.object.scl_track);
            fix_quat(&n->data.object.rot_track);
            break;
        case LIB3DS_CAMERA_NODE:
            fix_lin3(&n->data.camera.pos_track);
            fix_lin1(&n->data.camera.fov_track);
            fix_lin1(&n->data.camera.roll_track);
            break;
        case LIB3DS_TARGET_NODE:
            fix_lin3(&n->data.target.pos_track);
            break;
        default:
            break;
        }
        l3fix_nodes(n->childs);
    }
}


Lib3dsNode *l3_find_node(Lib3dsNode *n, const char *name, Lib3dsNodeTypes type)
{
    for (; n; n = n->next) {
        Lib3dsNode *q;
        if (n->type == type && !strcmp(n->name, name))
            return n;
        if ((q = l3_find_node(n->childs, name, type)) != NULL)
            return q;
    }
    return NULL;
}

int l3_under_camera(const Lib3dsNode *n)
{
    for (n = n->parent; n; n = n->parent)
        if (n->type == LIB3DS_CAMERA_NODE)
            return 1;
    return 0;
}
