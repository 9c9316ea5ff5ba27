/* adaptive_events.c - what can happen at the end of an accepted step, for every method: the cart crossing the
 * track's edge inside the step, the state turning non-finite or running away, the end time; and
 * accept_step, which every method calls on each of its accepted steps.
 *
 * The track (x_max = INFINITY: none; the test costs one predictable branch per accepted step).  A method
 * decides whether its accepted step from (t, y) to (t_new, y_new) is searched for a crossing of
 * |x| = x_max (the explicit pairs: when |x_new| > x_max, or when the cubic Hermite bound
 * max(|x|, |x_new|) + 4/27 h (|xdot| + |xdot_new|) of x over the step, taken with a safety factor of 3,
 * reaches x_max; BDF, whose dense output costs no evaluation: every step).  The search evaluates x by the
 * step's dense output at the 7 interior points theta = k/8 and takes y_new at theta = 1; the first of these
 * points beyond the track brackets the crossing with the point before it, and the Illinois method (regula
 * falsi) on s x(theta) - x_max, s the side crossed, narrows the bracket to 2^-50 of the step (so the event
 * time is found to about 1e-15 of the step, far below the error of the dense output itself).  Guaranteed:
 * a crossing is found whenever the dense output of x is beyond the track at the end of a searched step or at
 * one of those interior points; an excursion that leaves and re-enters the track between two neighbouring
 * points (within 1/8 of a step) is not seen.  An off-track run gets the outputs up to the event time by dense
 * output as usual; its t_reached is the event time, and its final state the dense output there, on the edge
 * of the track (|x| = x_max to the rounding of the root).  A run that starts off the track stops at t0.
 */

/* The first crossing of the track's edge in the accepted step of run R (dense output D): theta in (0, 1] of
 * the event, or 0 if no sampled point of the step is off the track.  See the header for what is found. */
static __attribute__((noinline)) double crossing(const problem *P, const run_state *R, const dense_output *D) {
    enum { SAMPLES = 8 };
    double lo = 0.0, x_lo = R->y[PENDULUM_IX], hi = 0.0, x_hi = 0.0;
    int k = 1;
    for (; k <= SAMPLES; ++k) {
        hi = (double)k / SAMPLES;
        x_hi = k < SAMPLES ? dense_x(D, R->y, hi) : R->y_new[PENDULUM_IX];
        if (!(fabs(x_hi) <= P->x_max)) break; /* off the track (or NaN, which ends the run anyway) */
        lo = hi;
        x_lo = x_hi;
    }
    if (k > SAMPLES) return 0.0;
    const double side = x_hi < 0.0 ? -1.0 : 1.0;
    double g_lo = side * x_lo - P->x_max, g_hi = side * x_hi - P->x_max; /* g_lo <= 0 < g_hi */
    double w_lo = g_lo, w_hi = g_hi; /* the Illinois method's weighted values */
    int kept = 0;                    /* the end kept by the last iteration: -1 lo, +1 hi */
    for (int iteration = 0; iteration < 200 && hi - lo > 0x1p-50; ++iteration) {
        double c = hi - w_hi * (hi - lo) / (w_hi - w_lo);
        if (!(c > lo && c < hi)) c = 0.5 * (lo + hi);
        const double g = side * dense_x(D, R->y, c) - P->x_max;
        if (g == 0.0) return c;
        if (g < 0.0) {
            lo = c, g_lo = w_lo = g;
            if (kept == 1) w_hi *= 0.5;
            kept = 1;
        } else { /* beyond the edge, or NaN */
            hi = c, g_hi = w_hi = g;
            if (kept == -1) w_lo *= 0.5;
            kept = -1;
        }
    }
    return -g_lo < g_hi ? (lo > 0.0 ? lo : hi) : hi; /* the end nearer the edge (never theta = 0) */
}

/* The end of an accepted step of run R from (t, y) to (t_new, y_new), whatever the method (which has done its
 * own step control and counted the step): the crossing of the track's edge if `search`, the outputs the step
 * covers (by the dense output D; one that falls on t_new takes y_new), the trace rows, the step taken, and the
 * checks of the new state (y_new and, if not NULL, f_new = f(y_new)).  D may be NULL only when the step holds
 * no output time, is not searched and the trace has no sub-samples.  order: the BDF order of the step, 0 for
 * an explicit pair.  Returns 1 if the run is over (its status says how). */
static inline __attribute__((always_inline)) int accept_step(const problem *P, run_state *R, const dense_output *D,
                                                             int search, int order, const double *f_new) {
    const double *t_out = P->t_out;
    const double theta_event = search ? crossing(P, R, D) : 0.0; /* > 0: the cart leaves the track there */
    if (theta_event > 0.0) { /* outputs up to the event, the event state, and the end of the run */
        const double t_event = theta_event < 1.0 ? R->t + theta_event * R->step : R->t_new;
        double y_event[NX];
        if (theta_event < 1.0)
            dense_eval(D, R->y, theta_event, y_event);
        else
            for (int i = 0; i < NX; ++i) y_event[i] = R->y_new[i];
        outputs_before(P, R, D, t_event);
        if (R->next < P->n_out && t_out[R->next] == t_event) {
            for (int i = 0; i < NX; ++i) R->out[R->next * NX + i] = y_event[i];
            ++R->next;
        }
        if (R->trace != NULL) trace_step(R, D, theta_event, t_event, y_event, order);
        R->t = t_event;
        for (int i = 0; i < NX; ++i) R->y[i] = y_event[i];
        R->status = STATUS_OFF_TRACK;
        return 1;
    }
    if (R->next < P->n_out && t_out[R->next] < R->t_new) outputs_before(P, R, D, R->t_new); /* inside the step */
    if (R->next < P->n_out && t_out[R->next] == R->t_new) { /* an output at the end of the step */
        for (int i = 0; i < NX; ++i) R->out[R->next * NX + i] = R->y_new[i];
        ++R->next;
    }
    if (R->trace != NULL) trace_step(R, D, 1.0, R->t_new, R->y_new, order);
    R->t = R->t_new;
    for (int i = 0; i < NX; ++i) R->y[i] = R->y_new[i];
    if (!all_finite(R->y) || (f_new != NULL && !all_finite(f_new))) {
        R->status = STATUS_NON_FINITE;
        return 1;
    }
    if (fabs(R->y[PENDULUM_IX] - R->x_ref) > P->runaway || fabs(R->y[PENDULUM_IXDOT]) > P->runaway) {
        R->status = STATUS_RUNAWAY;
        return 1;
    }
    return R->t >= P->t_end;
}
