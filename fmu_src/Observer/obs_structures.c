/* obs_structures.c -- the registry of structure types the engine runs.
 * Adding a structure: one C file defining its ObsStructureOps, one line here,
 * and its writer in vsensor/identify/observer_resource.py. */
#include <stddef.h>

#include "obs_engine.h"

extern const ObsStructureOps obs_linear_ops, obs_recursive_ops, obs_lpv_ops, obs_nsm_ops, obs_statespace_ops;

static const ObsStructureOps *const registry[] = {&obs_linear_ops, &obs_recursive_ops, &obs_lpv_ops, &obs_nsm_ops,
                                                   &obs_statespace_ops};

const ObsStructureOps *obs_structure_ops(uint32_t code)
{
    size_t k;
    for (k = 0; k < sizeof registry / sizeof registry[0]; k++)
        if (registry[k]->code == code) return registry[k];
    return NULL;
}
