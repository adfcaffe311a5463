/* obs_engine.h -- the generic observer engine: runs an identified virtual
 * sensor (identify/SPEC.md, "What an observer computes at each sample t")
 * from a program loaded out of the binary resource (obs_resource.c).
 *
 * The engine knows nothing of FMI: the FMU (model.c) and the fuzz harness
 * both drive it.  All state between samples is in ObsState, plain data of a
 * fixed size (copied verbatim as part of an FMU state); the program (dims,
 * coefficients) is read-only after loading.
 *
 * Structures plug in through ObsStructureOps: one C file per structure
 * (obs_linear.c, obs_recursive.c, obs_lpv.c, ...) listed in obs_structures.c. */
#ifndef OBS_ENGINE_H
#define OBS_ENGINE_H

#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

#define OBS_MAX_IN 16          /* input ports */
#define OBS_MAX_OUT 8          /* estimated outputs */
#define OBS_MAX_CORR 4         /* on-line corrections */
#define OBS_MAX_FEAT 256       /* features of the front end (the modal force bank: 204) */
#define OBS_MAX_ARGS 16        /* arguments (and weights) of one feature */
#define OBS_MAX_RING 128       /* largest lag + 1 */
#define OBS_MAX_WIDTH 2048     /* regressor entries */
#define OBS_MAX_DOMAIN 256     /* quantities of the validity domain (one per feature) */
#define OBS_MAX_SSTATE 4096    /* doubles of structure state */
#define OBS_MAX_DATA (1u << 22)/* doubles of structure data (coefficients) */
#define OBS_MAX_SOS 4          /* second-order sections of the output filter */
#define OBS_MAX_FILE (64u << 20)
#define OBS_ERRLEN 256

enum { OBS_OP_INPUT = 0, OBS_OP_LINEAR, OBS_OP_PRODUCT, OBS_OP_ABS, OBS_OP_RATIO, OBS_OP_FILTER, OBS_OP_DIGRESSIVE,
       OBS_N_OPS };
enum { OBS_CORR_WHEEL_RADIUS = 1 };
enum { OBS_DOMAIN_NONE = 0, OBS_DOMAIN_FEATURES, OBS_DOMAIN_INPUTS };
enum { OBS_BOUND_NONE = 0, OBS_BOUND_CONSTANT, OBS_BOUND_STRUCTURE };

/* Sequential little-endian reader over a buffer; every read is bounds
 * checked and the first failure is kept in err. */
typedef struct {
    const unsigned char *p;
    size_t n, pos;
    int failed;
    char err[OBS_ERRLEN];
} ObsReader;

int obs_fail(ObsReader *r, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
int obs_u32(ObsReader *r, uint32_t *v, const char *what);
int obs_u32_max(ObsReader *r, uint32_t *v, uint32_t lo, uint32_t hi, const char *what);
int obs_f64s(ObsReader *r, double *dst, size_t n, const char *what);   /* finite values */

typedef struct {
    uint32_t wheel[4], steer, ay;   /* input indices; ay = UINT32_MAX when absent */
    uint32_t hold_samples;
    double steer_max, speed_min, ay_max, slip_max, rate, max_correction, radius, initial[4];
} ObsWheelRadius;

typedef struct {
    uint32_t type;
    ObsWheelRadius wr;
} ObsCorrection;

typedef struct {
    uint32_t op, nargs, nweights;
    uint32_t args[OBS_MAX_ARGS];
    double weights[OBS_MAX_ARGS];
    int32_t lag;                    /* -1: computed, not in the regressor */
} ObsFeature;

struct ObsProgram;
struct ObsStructure;

typedef struct {
    uint32_t code;
    const char *name;
    int has_bound;                  /* computes a pointwise bound */
    /* read the structure's block; set s->nstate, allocate s->data (one calloc) */
    int (*load)(ObsReader *r, struct ObsStructure *s, const struct ObsProgram *p);
    /* one sample: x the corrected inputs, ws the standardised regressor, f the
     * features; first on the first sample (initialise the state from it) */
    void (*step)(const struct ObsStructure *s, const struct ObsProgram *p, double *state, int first,
                 const double *x, const double *ws, const double *f, double *z, double *bound);
} ObsStructureOps;

typedef struct ObsStructure {
    const ObsStructureOps *ops;
    uint32_t dim[8];                /* the structure's own dimensions */
    size_t nstate, ndata;
    double *data;
    struct ObsStructure *sub;       /* a nested structure (the NSM's prior), owned */
} ObsStructure;

typedef struct ObsProgram {
    uint32_t n_in, n_out;
    double sample_time;
    double in_min[OBS_MAX_IN], in_max[OBS_MAX_IN];
    uint32_t n_corr;
    ObsCorrection corr[OBS_MAX_CORR];
    uint32_t n_feat, ring, width;   /* ring: largest lag + 1 */
    ObsFeature feat[OBS_MAX_FEAT];
    double mean[OBS_MAX_WIDTH], scale[OBS_MAX_WIDTH];
    uint32_t domain_of, n_domain;
    uint32_t domain_idx[OBS_MAX_DOMAIN];
    double domain_min[OBS_MAX_DOMAIN], domain_max[OBS_MAX_DOMAIN];
    uint32_t bound_type;
    double bound[OBS_MAX_OUT];
    uint32_t n_sos;                 /* output filter: sections b0 b1 b2 1 a1 a2, unit initial state */
    double sos[OBS_MAX_SOS][6], sos_zi[OBS_MAX_SOS][2];
    ObsStructure st;
    int loaded;
} ObsProgram;

typedef struct {
    int started;
    int ring_head;
    long long corr_count[OBS_MAX_CORR];
    double corr_s[OBS_MAX_CORR][4];
    double last_x[OBS_MAX_IN];      /* last finite raw inputs */
    double filt_z[OBS_MAX_FEAT];    /* state of each filter feature (scipy.signal.lfilter's z) */
    double ring[OBS_MAX_FEAT * OBS_MAX_RING];
    double sstate[OBS_MAX_SSTATE];
    double sos_z[OBS_MAX_OUT][OBS_MAX_SOS][2];   /* output filter state (scipy.signal.sosfilt's zi) */
    double z[OBS_MAX_OUT], bound[OBS_MAX_OUT];
    int valid;
} ObsState;

/* Load a resource image; 0 on success, else -1 with the reason in err. */
int obs_load(ObsProgram *p, const unsigned char *buf, size_t n, char *err, size_t errlen);
void obs_free(ObsProgram *p);
uint32_t obs_crc32(const unsigned char *buf, size_t n);

/* Reset the state (the next sample is the first). */
void obs_reset(const ObsProgram *p, ObsState *s);
/* One sample from the raw inputs x[n_in]: z, bound and valid in s. */
void obs_sample(const ObsProgram *p, ObsState *s, const double *x);

/* The registry (obs_structures.c). */
const ObsStructureOps *obs_structure_ops(uint32_t code);

/* Shared by the DVS structures: coefficients[k] . ws + intercept[k]. */
double obs_dot(const double *a, const double *b, size_t n);
/* Read a structure code and its block into s (the registry's load); 0 or -1. */
int obs_load_structure(ObsReader *r, ObsStructure *s, const struct ObsProgram *p, const char *what);
/* Free a structure's data and its nested structures. */
void obs_structure_free(ObsStructure *s);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
