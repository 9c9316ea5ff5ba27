/* adaptive_rk.c - the stepping loop of the explicit pairs (adaptive_tableaux.c), written once, and their
 * step-size control.
 *
 * Step control follows SciPy's solve_ivp: the error norm is the RMS over the components of
 * err / (atol + rtol max(|y|, |y_new|)) (DOP853: the 5th-order estimate corrected by the 3rd-order one,
 * as in dop853.f); a step is accepted when the norm is below 1; the next step is the step times
 * safety * err^(-alpha) * err_old^beta within [min_factor, max_factor], alpha = 1/(q + 1) - w beta
 * (the PI controller of dopri5.f, w = 0.75, and of dop853.f, w = 0.2; beta = 0 is SciPy's controller), it
 * does not grow right after a rejection, and the first step is chosen as in SciPy's select_initial_step
 * (adaptive_run.c).  Output times are hit by dense output, never by stepping to them; only the end time is
 * stepped to.
 *
 * Batches: each thread integrates up to PENDULUM_MAX_LANES runs in lockstep, one step attempt of each per
 * round, so that the evaluations of independent runs overlap in the processor.  A run's arithmetic does not
 * depend on its lane, its neighbours or the thread count: batch results equal single runs.  The loop is
 * specialised per tableau (runs_dopri5, runs_dop853), so that the compiler folds its coefficients.
 */

/* The input of stage s: y + h sum_{j < s} a[s][j] K[j] (zero coefficients skipped). */
static inline __attribute__((always_inline)) void stage_input(const tableau *T, int s, const double *y, double h,
                                                              double K[][NX], double *stage) {
    for (int i = 0; i < NX; ++i) {
        double sum = 0.0;
        UNROLL
        for (int j = 0; j < s; ++j)
            if (T->a[s][j] != 0.0) sum += T->a[s][j] * K[j][i];
        stage[i] = y[i] + h * sum;
    }
}

/* The square of the error norm of a step of size h from y to y_new (NaN if non-finite).  The step is
 * accepted when it is below 1; the controller takes its logarithm, so no square root is needed. */
static inline __attribute__((always_inline)) double error_norm2(const tableau *T, const double *y,
                                                                const double *y_new, double h, double K[][NX],
                                                                double rtol, double atol) {
    double norm5 = 0.0, norm3 = 0.0;
    for (int i = 0; i < NX; ++i) {
        const double scale = atol + rtol * MAX(fabs(y[i]), fabs(y_new[i]));
        double err5 = 0.0, err3 = 0.0;
        UNROLL
        for (int j = 0; j <= T->stages; ++j) {
            if (T->e[j] != 0.0) err5 += T->e[j] * K[j][i];
            if (T->two_estimates && T->e3[j] != 0.0) err3 += T->e3[j] * K[j][i];
        }
        err5 /= scale;
        norm5 += err5 * err5;
        if (T->two_estimates) {
            err3 /= scale;
            norm3 += err3 * err3;
        }
    }
    if (!T->two_estimates) return h * h * (norm5 / NX);
    if (norm5 == 0.0 && norm3 == 0.0) return 0.0;
    return h * h * norm5 * (norm5 / ((norm5 + 0.01 * norm3) * NX));
}

/* The dense output of the step from y (K[0]) to y_new (K[s]) of size h: its extra stages K[s + 1 ..], then
 * the terms of Hairer's form (adaptive_dense.c). */
static inline __attribute__((always_inline)) void rk_dense(const tableau *T, const double *gains,
                                                           const double *params, const double *y,
                                                           const double *y_new, double h, double K[][NX],
                                                           dense_output *D) {
    UNROLL
    for (int k = 0; k < T->dense_stages; ++k) {
        double stage[NX];
        stage_input(T, T->stages + 1 + k, y, h, K, stage);
        rhs(stage, gains, params, K[T->stages + 1 + k]);
    }
    const int last = T->stages + T->dense_stages;
    D->terms = 3 + T->dense_rows;
    D->hairer = 1;
    for (int i = 0; i < NX; ++i) {
        const double dy = y_new[i] - y[i];
        D->F[0][i] = dy;
        D->F[1][i] = h * K[0][i] - dy;
        D->F[2][i] = 2.0 * dy - h * (K[0][i] + K[T->stages][i]);
        UNROLL
        for (int r = 0; r < T->dense_rows; ++r) {
            double sum = 0.0;
            UNROLL
            for (int j = 0; j <= last; ++j)
                if (T->d[r][j] != 0.0) sum += T->d[r][j] * K[j][i];
            D->F[3 + r][i] = h * sum;
        }
    }
}

/* The factor of the next step: safety err^(-alpha) err_old^beta within [min_factor, max_factor] after an
 * accepted step (at most 1 right after a rejection; max_factor for err = 0), and safety err^(-alpha), at
 * least min_factor, after a rejected one (min_factor for a non-finite err).  log_err is log(err),
 * log_err_old log(max(err_old, 1e-4)) of the last accepted step. */
static inline double step_factor(const controller *ctl, double alpha, int accepted, double log_err,
                                 double log_err_old, int after_rejection) {
    if (!accepted) {
        if (!(log_err < INFINITY)) return ctl->min_factor;
        const double proposed = ctl->safety * exp(-alpha * log_err);
        return MAX(ctl->min_factor, proposed);
    }
    double factor = ctl->max_factor;
    if (log_err > -INFINITY) {
        const double proposed = ctl->safety * exp(-alpha * log_err + ctl->beta * log_err_old);
        factor = MIN(ctl->max_factor, MAX(ctl->min_factor, proposed));
    }
    return after_rejection ? MIN(1.0, factor) : factor;
}

/* One step attempt of each of the n runs R[0..n-1], stage by stage across the runs: y_new, K[1..s] and
 * the squared error norm err2[l]. */
static inline __attribute__((always_inline)) void attempt(const tableau *T, const problem *P, run_state **R, int n,
                                                          double *err2) {
    double stage[PENDULUM_MAX_LANES][NX];
    for (int l = 0; l < n; ++l) {
        double t_new = R[l]->t + R[l]->h;
        if (t_new > P->t_end) t_new = P->t_end;
        R[l]->t_new = t_new;
        R[l]->step = t_new - R[l]->t;
    }
    UNROLL
    for (int s = 1; s < T->stages; ++s) {
        for (int l = 0; l < n; ++l) stage_input(T, s, R[l]->y, R[l]->step, R[l]->K, stage[l]);
        for (int l = 0; l < n; ++l) rhs(stage[l], R[l]->gains, R[l]->params, R[l]->K[s]);
    }
    for (int l = 0; l < n; ++l) {
        run_state *r = R[l];
        for (int i = 0; i < NX; ++i) {
            double sum = 0.0;
            UNROLL
            for (int j = 0; j < T->stages; ++j)
                if (T->b[j] != 0.0) sum += T->b[j] * r->K[j][i];
            r->y_new[i] = r->y[i] + r->step * sum;
        }
    }
    for (int l = 0; l < n; ++l) rhs(R[l]->y_new, R[l]->gains, R[l]->params, R[l]->K[T->stages]);
    for (int l = 0; l < n; ++l)
        err2[l] = error_norm2(T, R[l]->y, R[l]->y_new, R[l]->step, R[l]->K, P->rtol, P->atol);
}

/* Whether the accepted step of run R may take the cart off the track: |x_new| > x_max, or the cubic Hermite
 * bound max(|x|, |x_new|) + 4/27 h (|xdot| + |xdot_new|) of x over the step, times 3, reaches x_max. */
static inline int may_leave(const tableau *T, const problem *P, const run_state *R) {
    const double x = fabs(R->y[PENDULUM_IX]), x_new = fabs(R->y_new[PENDULUM_IX]);
    const double speeds = fabs(R->K[0][PENDULUM_IX]) + fabs(R->K[T->stages][PENDULUM_IX]);
    return x_new > P->x_max || MAX(x, x_new) + (3.0 * 4.0 / 27.0) * R->step * speeds >= P->x_max;
}

/* Accept or reject the attempt of run R (squared error norm err2): the next step size and, for an accepted
 * step, its dense output where the step needs it (accept_step, adaptive_events.c, does the rest).  If `dense` is not
 * NULL, the dense output of an accepted step is formed there in any case (AUTO's switch to BDF starts from
 * it).  Returns 1 if the run is over (its status says how). */
static inline __attribute__((always_inline)) int rk_conclude(const tableau *T, const problem *P, run_state *R,
                                                             double err2, dense_output *dense) {
    const double log_err = 0.5 * log(err2);
    R->evaluations += T->stages;
    if (!(err2 < 1.0)) { /* rejected, also when the error is NaN */
        ++R->rejected;
        R->trial_nonfinite = !(err2 < INFINITY);
        R->h = R->step * step_factor(&P->ctl, P->alpha, 0, log_err, R->log_err_old, R->after_rejection);
        R->after_rejection = 1;
        return 0;
    }
    ++R->accepted;
    R->trial_nonfinite = 0;
    R->h = R->step * step_factor(&P->ctl, P->alpha, 1, log_err, R->log_err_old, R->after_rejection);
    R->log_err_old = MAX(log_err, LOG_MIN_ERR_OLD);
    R->after_rejection = 0;
    const int search =
        P->x_max < INFINITY && may_leave(T, P, R) && all_finite(R->y_new) && all_finite(R->K[T->stages]);
    const int inside = R->next < P->n_out && P->t_out[R->next] < R->t_new;
    const int sampled = R->trace != NULL && R->trace_samples > 1;
    dense_output own;
    dense_output *D = dense != NULL ? dense : &own;
    const int formed = dense != NULL || search || inside || sampled;
    if (formed) {
        rk_dense(T, R->gains, R->params, R->y, R->y_new, R->step, R->K, D);
        R->evaluations += T->dense_stages;
    }
    for (int i = 0; i < NX; ++i) R->K[0][i] = R->K[T->stages][i]; /* FSAL: f(y_new) starts the next step */
    return accept_step(P, R, formed ? D : NULL, search, 0, R->K[0]);
}

/* The runs this thread takes, chunk by chunk from the shared counter, `lanes` of them in lockstep. */
static inline __attribute__((always_inline)) void integrate_runs(const tableau *T, const problem *P, const batch *B,
                                                                 int lanes, int64_t *counter, int64_t chunk) {
    run_state slots[PENDULUM_MAX_LANES];
    run_state *active[PENDULUM_MAX_LANES];
    int64_t run_of[PENDULUM_MAX_LANES]; /* by slot */
    int free_slots[PENDULUM_MAX_LANES], n_free = lanes, n = 0;
    double err2[PENDULUM_MAX_LANES];
    int64_t next = 0, stop = 0;
    for (int k = 0; k < lanes; ++k) free_slots[k] = lanes - 1 - k;
    for (;;) {
        while (n_free > 0) { /* fill the idle lanes */
            if (next == stop) {
                const int64_t first = claim_chunk(counter, chunk);
                if (first >= B->n_runs) break;
                next = first;
                stop = MIN(first + chunk, B->n_runs);
            }
            const int64_t r = next++;
            const int slot = free_slots[--n_free];
            run_state *R = &slots[slot];
            bind_run(P, B, r, R);
            if (start(P, R, B->x0 + r * B->x0_stride, T->error_order)) {
                finish(P, B, r, R);
                free_slots[n_free++] = slot;
                continue;
            }
            run_of[slot] = r;
            active[n++] = R;
        }
        if (n == 0) break;
        for (int l = 0; l < n; ++l) {
            if (must_stop(P, active[l])) {
                const int slot = (int)(active[l] - slots);
                finish(P, B, run_of[slot], active[l]);
                free_slots[n_free++] = slot;
                active[l--] = active[--n];
            }
        }
        if (n == 0) continue;
        attempt(T, P, active, n, err2);
        for (int l = 0, m = n; l < m; ++l) {
            if (rk_conclude(T, P, active[l], err2[l], NULL)) {
                const int slot = (int)(active[l] - slots);
                finish(P, B, run_of[slot], active[l]);
                free_slots[n_free++] = slot;
                active[l] = NULL;
            }
        }
        int kept = 0; /* compact the lanes that go on */
        for (int l = 0; l < n; ++l)
            if (active[l] != NULL) active[kept++] = active[l];
        n = kept;
    }
}

/* One specialisation of the loop per tableau, so that the compiler folds its coefficients. */
static void runs_dopri5(const problem *P, const batch *B, int lanes, int64_t *counter, int64_t chunk) {
    integrate_runs(&DOPRI5, P, B, lanes, counter, chunk);
}

static void runs_dop853(const problem *P, const batch *B, int lanes, int64_t *counter, int64_t chunk) {
    integrate_runs(&DOP853, P, B, lanes, counter, chunk);
}

/* One step of size h from y, for tests: y_new, the error norm, and the dense output at
 * theta[0..n_theta-1] into dense (n_theta, NX). */
static inline __attribute__((always_inline)) void one_step(const tableau *T, const double *y, const double *gains,
                                                           const double *params, double h, double rtol,
                                                           double atol, const double *theta, int64_t n_theta,
                                                           double *y_new, double *err, double *dense) {
    const problem P = {.t_out = &h, .n_out = 1, .t0 = 0.0, .t_end = h, .rtol = rtol, .atol = atol,
                       .runaway = INFINITY, .x_max = INFINITY, .max_steps = 1, .ctl = {0.9, 0.2, 10.0, 0.0}};
    run_state R = {.gains = gains, .params = params, .t = 0.0, .h = h};
    run_state *lanes[1] = {&R};
    double err2;
    dense_output D;
    for (int i = 0; i < NX; ++i) R.y[i] = y[i];
    rhs(R.y, gains, params, R.K[0]);
    attempt(T, &P, lanes, 1, &err2);
    *err = sqrt(err2);
    for (int i = 0; i < NX; ++i) y_new[i] = R.y_new[i];
    rk_dense(T, gains, params, R.y, R.y_new, R.step, R.K, &D);
    for (int64_t k = 0; k < n_theta; ++k) dense_eval(&D, R.y, theta[k], dense + k * NX);
}
