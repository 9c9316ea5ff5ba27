/* adaptive_auto.c - method AUTO: DOP853, switching to BDF where the problem is stiff (the idea of LSODA).
 *
 * DOP853 (adaptive_rk.c) watches its own steps as dop853.f does: after an accepted step, h |lambda| is
 * estimated by h ||f(y_new) - f(y_12)|| / ||y_new - y_12|| (y_12 the input of the 12th stage, which sits at
 * t + h).  When it stays above STIFF_BOUND for STIFF_STEPS accepted steps, the run goes on with BDF
 * (adaptive_bdf.c).  The bound is a quarter of DOP853's stability interval (6.1), not near it: a BDF step
 * costs about two evaluations against DOP853's 12 to 15, so BDF pays off well before DOP853's step is limited
 * by stability, wherever a fast mode has decayed and stays decayed; the 30 steps keep the switch out of a
 * swing-up, where h |lambda| passes 1.5 in short bursts and BDF would take many short steps.  (Measured on
 * case 1 over rtol = atol = 1e-6 ... 1e-10: bounds of 2 and 3 with 15 steps needed up to 12 % more
 * evaluations; 1.5 with 15 steps switched inside the swing-up at 1e-6 and 1e-8 and was slower there.)  The
 * closed loop's upright mode of -113 1/s limits explicit steps by stability once the pendulum is up.
 *
 * A stretch starts at order 5 from the history of the last DOP853 step (its dense output at seven points h
 * apart, h a sixth of that step) instead of SciPy's order 1.  BDF goes back to DOP853 when h ||J||_inf (an
 * upper bound of h |lambda|, J the Jacobian of the stretch) stays below NONSTIFF_BOUND for NONSTIFF_STEPS
 * accepted steps that are at least as long as DOP853's last step before the stretch (BDF starts with short
 * steps), and a fresh Jacobian confirms it: DOP853 is then stable at that step, and needs no Jacobian.  Both
 * phases end their steps through accept_step (adaptive_events.c: outputs by dense output, the track,
 * runaway); BDF has its own step control (SciPy's).  Runs are integrated one per thread (no lanes).  Until it
 * first switches, AUTO takes exactly DOP853's steps.
 *
 * BDF controls the local error of the solution it carries on, where DOP853 controls the error of a lower-order
 * companion and carries on the higher-order solution: at one tolerance a BDF stretch ends up ten to
 * twenty times less accurate than a DOP853 stretch (the final states of the batch benchmark's subset, settled
 * runs: median error 9.5e-7 against 7.8e-8 at rtol = atol = 1e-7).  So that AUTO means one accuracy in both
 * of its phases, its BDF runs at BDF_TOLERANCE times the tolerances (rtol not below SciPy's floor of 100 machine
 * epsilons); method BDF runs at the tolerances as given.
 */
#define BDF_TOLERANCE 0.05
#define STIFF_BOUND 1.5
#define STIFF_STEPS 30
#define NONSTIFF_BOUND 1.5
#define NONSTIFF_STEPS 6

/* The tolerances of AUTO's BDF stretches, for the tolerances rtol and atol of the call. */
static inline bdf_tolerances auto_bdf_tolerances(double rtol, double atol) {
    return bdf_tolerances_of(MAX(BDF_TOLERANCE * rtol, 100.0 * DBL_EPSILON), BDF_TOLERANCE * atol);
}

/* h |lambda| of DOP853's accepted step of run R, estimated as dop853.f does (0 if not measurable). */
static inline double stiffness_estimate(const tableau *T, run_state *R) {
    double stage[NX], num = 0.0, den = 0.0;
    stage_input(T, T->stages - 1, R->y, R->step, R->K, stage);
    for (int i = 0; i < NX; ++i) {
        const double df = R->K[T->stages][i] - R->K[T->stages - 1][i], dy = R->y_new[i] - stage[i];
        num += df * df;
        den += dy * dy;
    }
    return den > 0.0 ? R->step * sqrt(num / den) : 0.0;
}

/* ||J||_inf of a column-major NX x NX matrix. */
static inline double norm_inf(const double *J) {
    double largest = 0.0;
    for (int i = 0; i < NX; ++i) {
        double row = 0.0;
        for (int j = 0; j < NX; ++j) row += fabs(J[j * NX + i]);
        largest = MAX(largest, row);
    }
    return largest;
}

/* Start a BDF stretch of run R at the end of its DOP853 step from y_old (dense output D, step size `step`):
 * order 5, h = step / 6, and D[0..6] the backward differences of the dense output at t - j h. */
static void bdf_from_dop853(run_state *R, const double *y_old, const dense_output *D, double step) {
    bdf_memory *M = &R->bdf;
    double v[BDF_MAX_ORDER + 2][NX];
    const int points = BDF_MAX_ORDER + 2;
    for (int i = 0; i < NX; ++i) v[0][i] = R->y[i];
    for (int j = 1; j < points; ++j) dense_eval(D, y_old, 1.0 - (double)j / (points - 1), v[j]);
    for (int k = 1; k < points; ++k) /* v[j] becomes nabla^k y at t - (j - k) h for j >= k */
        for (int j = points - 1; j >= k; --j)
            for (int i = 0; i < NX; ++i) v[j][i] = v[j - 1][i] - v[j][i];
    for (int j = 0; j < points; ++j)
        for (int i = 0; i < NX; ++i) M->D[j][i] = v[j][i];
    for (int i = 0; i < NX; ++i) M->D[BDF_MAX_ORDER + 2][i] = 0.0;
    M->order = BDF_MAX_ORDER;
    R->h = step / (points - 1);
    M->equal_steps = 0;
    M->have_jacobian = M->jacobian_current = M->iteration_valid = 0;
}

/* Run R (started) from its start to its end under AUTO (its status says how it ended). */
static void integrate_auto(const problem *P, run_state *R) {
    int stiff = 0, count = 0; /* count: consecutive accepted steps that call for the other method */
    double h_explicit = 0.0;  /* the step DOP853 took last before the stretch */
    while (!must_stop(P, R)) {
        dense_output D;
        if (!stiff) {
            double err2, y_old[NX];
            run_state *lane[1] = {R};
            attempt(&DOP853, P, lane, 1, &err2);
            const int accepted = err2 < 1.0;
            const double h_lambda = accepted ? stiffness_estimate(&DOP853, R) : 0.0;
            if (accepted) count = h_lambda > STIFF_BOUND ? count + 1 : 0;
            const int switching = count >= STIFF_STEPS; /* the step's dense output starts the BDF history */
            for (int i = 0; i < NX; ++i) y_old[i] = R->y[i];
            const double step = R->step;
            if (rk_conclude(&DOP853, P, R, err2, switching ? &D : NULL)) return;
            if (switching) {
                stiff = 1, count = 0;
                h_explicit = step;
                bdf_from_dop853(R, y_old, &D, step);
            }
        } else {
            const int order = bdf_attempt(P, R, &D);
            if (order == 0) {
                ++R->rejected;
                continue;
            }
            const double h_rho = R->step * norm_inf(R->bdf.J);
            if (bdf_accept(P, R, &D, order)) return;
            count = h_rho < NONSTIFF_BOUND && R->step >= h_explicit ? count + 1 : 0;
            if (count >= NONSTIFF_STEPS) {
                jacobian(R->y, R->gains, R->params, R->bdf.J);
                ++R->jacobians;
                R->bdf.have_jacobian = R->bdf.jacobian_current = 1;
                R->bdf.iteration_valid = 0;
                count = 0;
                if (R->step * norm_inf(R->bdf.J) < NONSTIFF_BOUND) { /* confirmed: DOP853 from f(y) on */
                    stiff = 0;
                    rhs(R->y, R->gains, R->params, R->K[0]);
                    ++R->evaluations;
                    R->log_err_old = LOG_MIN_ERR_OLD;
                    R->after_rejection = 0;
                }
            }
        }
    }
}
