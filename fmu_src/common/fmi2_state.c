/*
 * fmi2_state.c -- FMU state of the common FMI 2.0 layer: fmi2GetFMUstate,
 * fmi2SetFMUstate, fmi2FreeFMUstate and the serialisation functions.
 *
 * A snapshot is the instance's VsState (variables and ModelState, plain data)
 * with what the layer needs to resume; restoring one rebuilds the model's
 * resources from the restored parameters.  The serialised form carries a
 * header (model, guid, size, checksum) and is validated before anything is
 * overwritten.  The state machine and the logging are fmi2_layer.c's.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vs_layer.h"

/* An FMU state: the instance's VsState and what the layer needs to resume.
 * `magic` (first, so it can be read from any snapshot) identifies the model
 * and its interface, so a state of another FMU is refused. */
typedef struct {
    unsigned long long magic;
    VsState st;
    int fmi_state;
    int initialized;    /* taken after model_initialize: resources are needed */
    fmi2Real start_time, stop_time;
    int stop_time_defined;
} VsSnapshot;

/* FNV-1a, 64 bit */
static unsigned long long fnv1a(const void *data, size_t n, unsigned long long h)
{
    const unsigned char *p = (const unsigned char *)data;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

static unsigned long long model_magic(void)
{
    return fnv1a(MODEL_GUID, strlen(MODEL_GUID), 14695981039346656037ULL);
}

static int one_state(int s)
{
    return s != 0 && (s & (s - 1)) == 0 && (s & MASK_FMU_STATE) == s;
}

/* Why a snapshot cannot be restored, or NULL when it can. */
static const char *snapshot_problem(const VsSnapshot *s)
{
    if (s->magic != model_magic()) return "it is not a state of this FMU (model or guid differs)";
    if (!one_state(s->fmi_state)) return "its FMI state is corrupt";
    if ((s->fmi_state & (VS_STEP_COMPLETE | VS_STEP_FAILED | VS_STEP_CANCELED | VS_TERMINATED)) &&
        !s->initialized)
        return "it claims to be initialised but holds no initialised model";
    if (!isfinite(s->st.time) || !isfinite(s->start_time)) return "its time is not finite";
    return NULL;
}

static void take_snapshot(const VsInstance *c, VsSnapshot *s)
{
    memset(s, 0, sizeof *s);
    s->magic = model_magic();
    memcpy(&s->st, &c->st, sizeof s->st);
    s->fmi_state = c->fmi_state;
    s->initialized = c->resources_ready && !c->dirty;
    s->start_time = c->start_time;
    s->stop_time = c->stop_time;
    s->stop_time_defined = c->stop_time_defined;
}

static fmi2Status restore_snapshot(VsInstance *c, const VsSnapshot *s, const char *fn)
{
    const char *problem = snapshot_problem(s);
    if (problem) return vs_fail(c, "%s: the FMU state cannot be restored: %s", fn, problem);
    memcpy(&c->st, &s->st, sizeof c->st);
    c->start_time = s->start_time;
    c->stop_time = s->stop_time;
    c->stop_time_defined = s->stop_time_defined;
    if (s->initialized) {
        /* Resources derive from the parameters of the restored state; the
         * model state itself is the one saved. */
        if (vs_initialize_model(c) > fmi2Warning)
            return vs_fail(c, "%s: cannot rebuild the model from the restored state", fn);
        memcpy(&c->st, &s->st, sizeof c->st);
        c->dirty = 0;
    } else {
        vs_release_model(c);
        c->dirty = 1;
    }
    c->fmi_state = s->fmi_state;
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    VsSnapshot *s;
    CHECK_STATE("fmi2GetFMUstate", MASK_FMU_STATE)
    if (!FMUstate) return vs_fail(c, "fmi2GetFMUstate: FMUstate is NULL");
    s = (VsSnapshot *)(*FMUstate);
    if (!s) {
        s = (VsSnapshot *)calloc(1, sizeof *s);
        if (!s) return vs_fail(c, "fmi2GetFMUstate: out of memory");
        *FMUstate = s;
    }
    take_snapshot(c, s);
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate)
{
    CHECK_STATE("fmi2SetFMUstate", MASK_FMU_STATE)
    fmi2Status s;
    if (!FMUstate) return vs_fail(c, "fmi2SetFMUstate: FMUstate is NULL");
    s = restore_snapshot(c, (const VsSnapshot *)FMUstate, "fmi2SetFMUstate");
    if (s == fmi2OK) vs_log(c, fmi2OK, VS_LOG_EVENTS, "state restored at t = %.17g", c->st.time);
    return s;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    CHECK_STATE("fmi2FreeFMUstate", MASK_FMU_STATE)
    if (!FMUstate) return vs_fail(c, "fmi2FreeFMUstate: FMUstate is NULL");
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

/* Serialised form: a header naming the model, its guid, the size and a
 * checksum of the snapshot, then the snapshot. */
#define VS_MAGIC "vsensor-fmu-state-2"
typedef struct {
    char magic[24];
    char guid[48];
    unsigned long long size;
    unsigned long long checksum;
} VsSerialHeader;

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size)
{
    CHECK_STATE("fmi2SerializedFMUstateSize", MASK_FMU_STATE)
    if (!FMUstate || !size) return vs_fail(c, "fmi2SerializedFMUstateSize: NULL argument");
    *size = sizeof(VsSerialHeader) + sizeof(VsSnapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    VsSerialHeader h;
    CHECK_STATE("fmi2SerializeFMUstate", MASK_FMU_STATE)
    if (!FMUstate || !serializedState) return vs_fail(c, "fmi2SerializeFMUstate: NULL argument");
    if (size < sizeof h + sizeof(VsSnapshot))
        return vs_fail(c, "fmi2SerializeFMUstate: buffer of %u bytes is smaller than %u",
                    (unsigned)size, (unsigned)(sizeof h + sizeof(VsSnapshot)));
    memset(&h, 0, sizeof h);
    strncpy(h.magic, VS_MAGIC, sizeof h.magic - 1);
    strncpy(h.guid, MODEL_GUID, sizeof h.guid - 1);
    h.size = (unsigned long long)sizeof(VsSnapshot);
    h.checksum = fnv1a(FMUstate, sizeof(VsSnapshot), 14695981039346656037ULL);
    memcpy(serializedState, &h, sizeof h);
    memcpy(serializedState + sizeof h, FMUstate, sizeof(VsSnapshot));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    VsSerialHeader h;
    VsSnapshot *tmp;
    const char *problem;
    CHECK_STATE("fmi2DeSerializeFMUstate", MASK_FMU_STATE)
    if (!serializedState || !FMUstate) return vs_fail(c, "fmi2DeSerializeFMUstate: NULL argument");
    if (size != sizeof h + sizeof(VsSnapshot))
        return vs_fail(c, "fmi2DeSerializeFMUstate: %u bytes given, a %s state has %u", (unsigned)size,
                    MODEL_IDENTIFIER, (unsigned)(sizeof h + sizeof(VsSnapshot)));
    memcpy(&h, serializedState, sizeof h);
    h.magic[sizeof h.magic - 1] = '\0';
    h.guid[sizeof h.guid - 1] = '\0';
    if (strcmp(h.magic, VS_MAGIC) != 0 || strcmp(h.guid, MODEL_GUID) != 0 ||
        h.size != (unsigned long long)sizeof(VsSnapshot))
        return vs_fail(c, "fmi2DeSerializeFMUstate: the data is not a state of this %s (guid %s)",
                    MODEL_IDENTIFIER, MODEL_GUID);
    if (fnv1a(serializedState + sizeof h, sizeof(VsSnapshot), 14695981039346656037ULL) != h.checksum)
        return vs_fail(c, "fmi2DeSerializeFMUstate: the data is corrupt (checksum mismatch)");
    /* decode into a scratch snapshot; the caller's state is only overwritten when valid */
    tmp = (VsSnapshot *)calloc(1, sizeof *tmp);
    if (!tmp) return vs_fail(c, "fmi2DeSerializeFMUstate: out of memory");
    memcpy(tmp, serializedState + sizeof h, sizeof *tmp);
    problem = snapshot_problem(tmp);
    if (problem) {
        free(tmp);
        return vs_fail(c, "fmi2DeSerializeFMUstate: the data is corrupt: %s", problem);
    }
    if (*FMUstate) {
        memcpy(*FMUstate, tmp, sizeof *tmp);
        free(tmp);
    } else {
        *FMUstate = tmp;
    }
    return fmi2OK;
}
