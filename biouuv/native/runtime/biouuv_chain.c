/* One Gauss-Seidel communication step of a chain of FMI 2.0 co-simulation FMUs in one call from the master
 * (biouuv/cosim/chain.py says when the master uses it and what it does after a call that did not succeed).
 *
 * Each node in turn: copy its inputs inside the loop's buffer of doubles (identity connections only), one
 * fmi2SetReal with all of them, fmi2DoStep(t, h, fmi2True), one fmi2GetReal of its outputs into the buffer:
 * the same calls in the same order as the master's Python loop (Node.advance in biouuv/cosim/layout.py). */
#include <stddef.h>

typedef int (*set_real_fn)(void *, const unsigned int *, size_t, const double *);
typedef int (*get_real_fn)(void *, const unsigned int *, size_t, double *);
typedef int (*do_step_fn)(void *, double, double, int);

typedef struct {
    void *component;
    set_real_fn set_real; /* NULL: the node has no Real inputs */
    const unsigned int *in_vrs;
    size_t n_in;
    size_t in_start;       /* its inputs are buf[in_start .. in_start + n_in) */
    const size_t *sources; /* buf[sources[i]] is copied to buf[in_start + i] before the set */
    do_step_fn do_step;
    get_real_fn get_real; /* NULL: the node has no Real outputs */
    const unsigned int *out_vrs;
    size_t n_out;
    size_t out_start; /* its outputs go to buf[out_start .. out_start + n_out) */
} biouuv_chain_node;

enum { BIOUUV_CHAIN_SET = 0, BIOUUV_CHAIN_STEP = 1, BIOUUV_CHAIN_GET = 2 };

/* Nodes first .. count - 1 in turn. Returns count when every call returned fmi2OK or fmi2Warning (status
 * <= 1); else the index of the node whose call did not, with that call (BIOUUV_CHAIN_*) in *phase and its
 * status in *status: the calls before it are made, none after. */
__attribute__((visibility("default"))) int biouuv_chain_step(const biouuv_chain_node *nodes, int first, int count,
                                                             double t, double h, double *buf, int *phase,
                                                             int *status) {
    for (int k = first; k < count; ++k) {
        const biouuv_chain_node *node = &nodes[k];
        int s;
        if (node->set_real != NULL) {
            double *in = buf + node->in_start;
            for (size_t i = 0; i < node->n_in; ++i) in[i] = buf[node->sources[i]];
            s = node->set_real(node->component, node->in_vrs, node->n_in, in);
            if (s > 1) {
                *phase = BIOUUV_CHAIN_SET;
                *status = s;
                return k;
            }
        }
        s = node->do_step(node->component, t, h, 1);
        if (s > 1) {
            *phase = BIOUUV_CHAIN_STEP;
            *status = s;
            return k;
        }
        if (node->get_real != NULL) {
            s = node->get_real(node->component, node->out_vrs, node->n_out, buf + node->out_start);
            if (s > 1) {
                *phase = BIOUUV_CHAIN_GET;
                *status = s;
                return k;
            }
        }
    }
    return count;
}
