/* Fuzz harness of the observer's resource loader (fmu_src/Observer/obs_resource.c) and engine.
 *
 * libFuzzer:  clang -g -O1 -fsanitize=fuzzer,address,undefined -I fmu_src/Observer \
 *                 tests/fuzz/fuzz_observer_loader.c fmu_src/Observer/obs_*.c -lm
 * Without libFuzzer (-DOBS_FUZZ_MAIN, any C compiler with ASan/UBSan): a mutation loop over the
 * seed files given on the command line,
 *     ./fuzz ITERATIONS SEED_FILE... ; exit 0 when no run crashed or tripped a sanitizer.
 * Every input that loads is also run for a few samples, so the loaded dimensions are exercised. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "obs_engine.h"

static ObsProgram prog;
static ObsState state;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[OBS_ERRLEN];
    double x[OBS_MAX_IN];
    int k, i;
    if (obs_load(&prog, data, size, err, sizeof err) != 0) return 0;
    obs_reset(&prog, &state);
    for (k = 0; k < 8; k++) {
        for (i = 0; i < OBS_MAX_IN; i++) x[i] = (k + 1) * 0.7 * (i + 1) + (k == 5 ? 1e300 : 0.0);
        obs_sample(&prog, &state, x);
    }
    obs_free(&prog);
    return 0;
}

#ifdef OBS_FUZZ_MAIN
static uint64_t rng = 88172645463325252ULL;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    unsigned char *b;
    long size;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    size = ftell(f);
    fseek(f, 0, SEEK_SET);
    b = (unsigned char *)malloc((size_t)size + 64);
    *n = fread(b, 1, (size_t)size, f);
    fclose(f);
    return b;
}

int main(int argc, char **argv)
{
    long iters, it;
    int nseeds = argc - 2, s;
    unsigned char **seeds;
    size_t *sizes;
    if (argc < 3) return 2;
    iters = atol(argv[1]);
    seeds = (unsigned char **)calloc((size_t)nseeds, sizeof *seeds);
    sizes = (size_t *)calloc((size_t)nseeds, sizeof *sizes);
    for (s = 0; s < nseeds; s++)
        if (!(seeds[s] = slurp(argv[s + 2], &sizes[s]))) return 3;
    for (it = 0; it < iters; it++) {
        size_t n = sizes[it % nseeds], m, j;
        unsigned char *buf = (unsigned char *)malloc(n + 64);
        int flips = 1 + (int)(next() % 8), f, fix_crc = (int)(next() % 4 != 0);
        memcpy(buf, seeds[it % nseeds], n);
        for (f = 0; f < flips; f++) {
            size_t pos = (size_t)(next() % n);
            switch (next() % 4) {
            case 0: buf[pos] ^= (unsigned char)(1u << (next() % 8)); break;
            case 1: buf[pos] = (unsigned char)next(); break;
            case 2: memset(buf + pos, 0xFF, (n - pos) < 4 ? n - pos : 4); break;
            default: n = pos > 28 ? pos : n; break;     /* truncate */
            }
        }
        if (fix_crc && n >= 28) {        /* keep the header's size and the checksum right: reach the body */
            uint32_t crc;
            uint64_t total = n;
            for (j = 0; j < 8; j++) buf[16 + j] = (unsigned char)(total >> (8 * j));
            crc = obs_crc32(buf, n - 4);
            for (j = 0; j < 4; j++) buf[n - 4 + j] = (unsigned char)(crc >> (8 * j));
        }
        m = n;
        LLVMFuzzerTestOneInput(buf, m);
        free(buf);
    }
    printf("%ld executions, no finding\n", iters);
    for (s = 0; s < nseeds; s++) free(seeds[s]);
    free(seeds);
    free(sizes);
    return 0;
}
#endif
