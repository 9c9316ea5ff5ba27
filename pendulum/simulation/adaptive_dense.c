/* adaptive_dense.c - the dense output of one accepted step, and what is read from it: the output times inside the
 * step and the rows of the trace.
 *
 * Every method gives the dense output of its step from (t, y) to (t_new, y_new), step = t_new - t, as one
 * polynomial in theta = (t' - t) / step in one of two forms:
 *   Hairer's (the explicit pairs, adaptive_rk.c)
 *     y(t + theta step) = y + theta (F0 + (1 - theta) (F1 + theta (F2 + (1 - theta) (F3 + ...)))),
 *     F0 = y_new - y,  F1 = step K0 - F0,  F2 = 2 F0 - step (K0 + K_s),  F(3 + r) = step sum_j d[r][j] K_j;
 *   powers of theta (BDF, adaptive_bdf.c)
 *     y(t + theta step) = y + theta (F0 + theta (F1 + theta (F2 + ...))).
 * The methods form it only for the steps that need it (an output time inside the step, a possible crossing
 * of the track's edge, a trace with sub-samples).
 */

/* The dense output of one step: the terms F[0 .. terms - 1] of one of the two forms above. */
typedef struct {
    int terms;
    int hairer; /* 1: Hairer's form, 0: powers of theta */
    double F[MAX_DENSE_TERMS][NX];
} dense_output;

/* The nested product of dense_eval over `terms` terms (a constant where it is unrolled). */
#define DENSE_NEST(terms)                                                                                   \
    for (int i = 0; i < NX; ++i) {                                                                          \
        double acc = 0.0;                                                                                   \
        UNROLL                                                                                              \
        for (int k = (terms) - 1; k >= 0; --k) acc = (D->F[k][i] + acc) * weight[k & 1];                    \
        out[i] = y[i] + acc;                                                                                \
    }

/* y(t + theta step) from the dense output of the step from (t, y).  The number of terms of DOP853 (7) and
 * DOPRI5 (5) gets its own unrolled copy of the same arithmetic: an output costs half as much. */
static inline __attribute__((always_inline)) void dense_eval(const dense_output *D, const double *y, double theta,
                                                             double *out) {
    const double weight[2] = {theta, D->hairer ? 1.0 - theta : theta};
    switch (D->terms) {
    case 7:
        DENSE_NEST(7)
        return;
    case 5:
        DENSE_NEST(5)
        return;
    default:
        DENSE_NEST(D->terms)
    }
}

/* x(t + theta step) alone (the same arithmetic as dense_eval's for that component). */
static inline __attribute__((always_inline)) double dense_x(const dense_output *D, const double *y, double theta) {
    const double weight[2] = {theta, D->hairer ? 1.0 - theta : theta};
    double acc = 0.0;
    UNROLL
    for (int k = D->terms - 1; k >= 0; --k) acc = (D->F[k][PENDULUM_IX] + acc) * weight[k & 1];
    return y[PENDULUM_IX] + acc;
}

/* The outputs of run R before t_stop (in its accepted step), by the step's dense output D. */
static inline void outputs_before(const problem *P, run_state *R, const dense_output *D, double t_stop) {
    for (; R->next < P->n_out && P->t_out[R->next] < t_stop; ++R->next)
        dense_eval(D, R->y, (P->t_out[R->next] - R->t) / R->step, R->out + R->next * NX);
}

/* The trace rows of the accepted step of run R (from (R->t, R->y), of size R->step, not yet taken), which ends
 * at theta_end (1, or the crossing of the track's edge) in (t_end, y_end): with S = trace_samples, the S rows
 * (t + theta_k step, y(theta_k), order) at theta_k = theta_end k / S, k = 1 .. S, by the dense output D
 * (which may be NULL when S = 1); the last row is (t_end, y_end) itself.  Row n of the trace is sample
 * n % S + 1 of accepted step n / S + 1 (the rows beyond trace_capacity are dropped).  order: the BDF order of
 * the step, 0 for a step of an explicit pair. */
static __attribute__((noinline)) void trace_step(run_state *R, const dense_output *D, double theta_end,
                                                 double t_end, const double *y_end, int order) {
    const int samples = R->trace_samples;
    int64_t n = (R->accepted - 1) * samples;
    for (int k = 1; k <= samples && n < R->trace_capacity; ++k, ++n) {
        double *row = R->trace + n * (NX + 2);
        if (k == samples) {
            row[0] = t_end;
            for (int i = 0; i < NX; ++i) row[1 + i] = y_end[i];
        } else {
            const double theta = theta_end * ((double)k / samples);
            row[0] = R->t + theta * R->step;
            dense_eval(D, R->y, theta, row + 1);
        }
        row[NX + 1] = order;
    }
}
